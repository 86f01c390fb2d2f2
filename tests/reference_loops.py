"""The inner loops as they were written in Python (sim/control.py up to b364ba1), kept as the reference the JSBSim
system that replaced them (aircraft/systems/inner-loops.xml) is tested against: the same gains and arithmetic, run
from Python before each step instead of by JSBSim inside it (ArduPilot style: one small class per loop, gains
with units in their names from the aircraft's parameters, one ``step()`` per tick). A glider has no throttle:
airspeed is held by pitch.

Signs (JSBSim): +elevator = nose down, +aileron = roll right, -rudder opposes +sideslip.
"""
from __future__ import annotations

from dataclasses import dataclass
from math import isfinite

from sim.jsbsim_io import State
from sim.params import InnerGains


@dataclass
class Pid:
    """PI with derivative taken from a measured rate, integrator clamped to +-limit (anti-windup)."""

    kp: float
    ki: float
    kd: float
    limit: float
    integral: float = 0.0

    def step(self, error: float, rate: float, dt: float) -> float:
        """One tick. The clamp is ``min(max(...))`` written out (the same result without two builtin calls: the
        loops run every 120 Hz step)."""
        integral, limit = self.integral + self.ki * error * dt, self.limit
        integral = -limit if -limit > integral else integral
        self.integral = integral = limit if limit < integral else integral
        return self.kp * error + integral - self.kd * rate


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

    def step(self, state: State, bank_cmd_rad: float, airspeed_cmd_mps: float, dt: float) -> tuple[float, float, float]:
        """(aileron, rudder, elevator) commands for this state, each in [-1, 1]."""
        aileron = _clip(self.bank.step(bank_cmd_rad - state.bank_rad, state.roll_rate_rad_s, dt))
        rudder = _clip(-self.slip.step(state.sideslip_rad, 0.0, dt) + self.mix * aileron)
        # too slow -> lower the pitch command; nose above the command or rising -> push (+elevator)
        pitch_cmd = self.pitch_trim - self.speed.step(airspeed_cmd_mps - state.airspeed_mps, 0.0, dt)
        elevator = _clip(self.elevator_trim + self.pitch.step(state.pitch_rad - pitch_cmd,
                                                              -state.pitch_angle_rate_rad_s, dt))
        return aileron, rudder, elevator


def _clip(value: float) -> float:
    """``min(max(value, -1.0), 1.0)`` for a finite value (written out, as in ``Pid.step``), else 0."""
    if not isfinite(value):
        return 0.0
    value = -1.0 if -1.0 > value else value
    return 1.0 if 1.0 < value else value
