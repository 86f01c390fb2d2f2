"""Inner control loops of a glider (ArduPilot style: one small class per loop, gains in a dataclass with units in
the names, one ``step()`` per tick). A glider has no throttle: airspeed is held by pitch (the elevator).

Signs (JSBSim): +elevator = nose down, +aileron = roll right, -rudder opposes +sideslip.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

from sim.aircraft import property_nodes
from sim.units import FPS


@dataclass
class Pid:
    """PI with derivative taken from a measured rate, integrator clamped to +-limit (anti-windup)."""

    kp: float
    ki: float
    kd: float
    limit: float
    integral: float = 0.0

    def step(self, error: float, rate: float, dt: float) -> float:
        self.integral = min(max(self.integral + self.ki * error * dt, -self.limit), self.limit)
        return self.kp * error + self.integral - self.kd * rate


@dataclass(frozen=True)
class InnerGains:
    """Gains of the three inner loops; one instance per aircraft in :data:`INNER_GAINS`."""

    bank_kp_per_rad: float          # aileron per rad of bank error
    bank_ki_per_rad_s: float
    bank_kd_per_rad_s: float        # aileron per rad/s of roll rate
    bank_integral_limit: float      # aileron held by the integrator (sgs126 needs ~0.55 in turns)
    slip_kp_per_rad: float          # rudder per rad of sideslip
    slip_ki_per_rad_s: float
    aileron_rudder_mix: float       # rudder per unit aileron (negative: counters the ailerons' adverse yaw)
    speed_kp_rad_per_mps: float     # pitch command per m/s of airspeed error (outer, slow)
    speed_ki_rad_per_m: float
    pitch_kp_per_rad: float         # elevator per rad of pitch error (inner)
    pitch_kd_per_rad_s: float       # elevator per rad/s of pitch-angle rate (not body q: q != 0 in a turn)


INNER_GAINS = {
    # tuned on a 3 kg, 60 deg/s-rolling airframe: crisp bank, speed held within 0.1 m/s in 45 deg turns; the
    # stiff slip loop and the aileron-rudder mix keep sideslip under 1.5 deg through +-30 deg bank reversals
    # (8.5 deg with a 2/1 slip PI and no mix)
    "coopsoar-uav": InnerGains(2.0, 0.8, 0.25, 0.5, 20.0, 10.0, -0.4, 0.03, 0.01, 1.5, 0.3),
    # sgs126 rolls at ~7 deg/s and is heavy: a stiff, strongly rate-damped bank hold (with 2.5/1.0/0.6 it overshot
    # a 20 deg step to 31 deg and the path follower limit-cycled at +-45 m), a soft speed loop, and a stiff
    # sideslip PI because its rudder is weak (with the ArduPilot-like 2/1
    # gains it kept 2 deg of slip in 45 deg turns, which widened them by 12 %)
    "sgs126": InnerGains(8.0, 0.3, 4.0, 0.7, 10.0, 8.0, -0.2, 0.02, 0.003, 2.0, 1.0),
}


def inner_gains(aircraft: str) -> InnerGains:
    return INNER_GAINS.get(aircraft, INNER_GAINS["coopsoar-uav"])


class InnerLoops:
    """Bank hold (aileron), sideslip damper (rudder) and airspeed hold by pitch: airspeed error -> pitch command
    (slow PI around the trimmed pitch) -> elevator (PD on pitch). Elevator straight from airspeed error (one loop)
    excited the phugoid until it diverged after an updraft step; the cascade damps it."""

    def __init__(self, gains: InnerGains, elevator_trim: float = 0.0, pitch_trim_rad: float = 0.0):
        g = gains
        self.bank = Pid(g.bank_kp_per_rad, g.bank_ki_per_rad_s, g.bank_kd_per_rad_s, g.bank_integral_limit)
        self.slip = Pid(g.slip_kp_per_rad, g.slip_ki_per_rad_s, 0.0, 1.0)
        self.mix = g.aileron_rudder_mix
        self.speed = Pid(g.speed_kp_rad_per_mps, g.speed_ki_rad_per_m, 0.0, 0.3)
        self.pitch = Pid(g.pitch_kp_per_rad, 0.0, g.pitch_kd_per_rad_s, 0.0)
        self.elevator_trim, self.pitch_trim = elevator_trim, pitch_trim_rad
        self._outputs = None                 # (fdm, its command nodes), fetched on the first step

    @classmethod
    def after_trim(cls, fdm, aircraft: str, elevator_trim: float) -> "InnerLoops":
        """Loops for an fdm just trimmed (``sim.trim``): the trimmed elevator and pitch are their references."""
        return cls(inner_gains(aircraft), elevator_trim, fdm["attitude/theta-rad"])

    def step(self, fdm, bank_cmd_rad: float, airspeed_cmd_mps: float, dt: float) -> dict:
        """Read the state, write the three surface commands; returns them (for logging)."""
        phi, p = fdm["attitude/phi-rad"], fdm["velocities/p-rad_sec"]
        beta = fdm["aero/beta-rad"]
        speed = fdm["velocities/vtrue-fps"] * FPS
        theta, thetadot = fdm["attitude/theta-rad"], fdm["velocities/thetadot-rad_sec"]
        aileron = _clip(self.bank.step(bank_cmd_rad - phi, p, dt))
        rudder = _clip(-self.slip.step(beta, 0.0, dt) + self.mix * aileron)
        # too slow -> lower the pitch command; nose above the command or rising -> push (+elevator)
        pitch_cmd = self.pitch_trim - self.speed.step(airspeed_cmd_mps - speed, 0.0, dt)
        elevator = _clip(self.elevator_trim + self.pitch.step(theta - pitch_cmd, -thetadot, dt))
        if self._outputs is None or self._outputs[0] is not fdm:
            self._outputs = (fdm, property_nodes(fdm, "fcs/aileron-cmd-norm", "fcs/rudder-cmd-norm",
                                                 "fcs/elevator-cmd-norm"))
        out_aileron, out_rudder, out_elevator = self._outputs[1]
        out_aileron.set_double_value(aileron)
        out_rudder.set_double_value(rudder)
        out_elevator.set_double_value(elevator)
        return {"aileron": aileron, "rudder": rudder, "elevator": elevator}


def _clip(value: float) -> float:
    return min(max(value, -1.0), 1.0) if math.isfinite(value) else 0.0
