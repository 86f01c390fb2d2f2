"""Everything that touches JSBSim: loading a model (ours, from the ``aircraft`` package: ``sim.params.aircraft_dir``),
initial conditions, and reading and writing its properties — in SI. No other module reads or writes a JSBSim
property; unit conversion happens here (via ``sim.units``), once.

:class:`Airframe` is one JSBSim instance seen in SI: ``state()`` reads the flight state, ``set_controls`` and
``set_air`` write the surface commands and the air motion. It keeps JSBSim property *nodes*, not names: a node
read or write costs about 0.06 us where ``fdm[name]`` costs 0.38 us, which adds up in a 120 Hz loop.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass, fields
from pathlib import Path
from typing import NamedTuple

os.environ.setdefault("JSBSIM_DEBUG", "0")      # before the import: no banner
import jsbsim  # noqa: E402

from planner import G  # noqa: E402
from sim.guidance import PathAhead  # noqa: E402
from sim.params import AircraftError, GuidanceGains, InnerGains, aircraft_dir  # noqa: E402
from sim.units import FPS, FT, FT2, LBF, SLUG_FT3, m_to_ft, mps_to_fps  # noqa: E402

DEFAULT_DT = 1.0 / 120.0


@dataclass(frozen=True)
class InitialState:
    """Where a flight starts, in SI: height above ground, true airspeed, compass heading, bank, flight path."""

    height_m: float
    airspeed_mps: float
    heading_deg: float = 0.0
    bank_deg: float = 0.0
    gamma_deg: float = 0.0
    lat_deg: float = 0.0
    lon_deg: float = 0.0
    terrain_m: float = 0.0


class State(NamedTuple):
    """The SI flight state: position (geodetic, height above ground), air and ground velocity, attitude and
    the rates the inner loops damp with (roll rate p, pitch-angle rate; not body q, which a turn makes non-zero).
    A named tuple: it is built every step, and a tuple is the cheapest record Python builds."""

    t: float
    lat_deg: float
    lon_deg: float
    height_m: float
    airspeed_mps: float
    climb_mps: float
    bank_rad: float
    pitch_rad: float
    heading_rad: float
    sideslip_rad: float
    alpha_rad: float
    v_east_mps: float
    v_north_mps: float
    roll_rate_rad_s: float
    pitch_angle_rate_rad_s: float

    @property
    def finite(self) -> bool:
        return math.isfinite(self.lat_deg + self.lon_deg + self.height_m + self.airspeed_mps)

    @property
    def ground_velocity(self) -> complex:
        return complex(self.v_east_mps, self.v_north_mps)


_make_state = State._make
_STATE_PROPERTIES = ("simulation/sim-time-sec", "position/lat-geod-deg", "position/long-gc-deg", "position/h-agl-ft",
                     "velocities/vtrue-fps", "velocities/h-dot-fps", "attitude/phi-rad", "attitude/theta-rad",
                     "attitude/psi-rad", "aero/beta-rad", "aero/alpha-rad", "velocities/v-east-fps",
                     "velocities/v-north-fps", "velocities/p-rad_sec", "velocities/thetadot-rad_sec")


_PATH_PROPERTIES = ("course-rad", "tangent-east", "tangent-north", "curvature-per-m", "course-turn-per-m",
                    "cross-track-m", "velocity-error-east-mps", "velocity-error-north-mps", "drift-east-mps",
                    "drift-north-mps", "bank-limit-rad", "east-m", "north-m")


def _moving_with_the_air(fdm, s: InitialState, alpha_deg: float, wind_mps: tuple[float, float]) -> None:
    """Start in a wind with the given airspeed relative to the air, not to the ground.

    JSBSim's run_ic() sets the atmosphere's wind from ``ic/vw-mag-fps`` and ``ic/vw-dir-deg`` (the compass
    direction the air moves towards) but, measured here (JSBSim 1.3.3), derives the ground velocity from ``ic/vt-fps``
    with that wind the wrong way round, so the aircraft would start 2 |wind| off its airspeed and trade the
    difference for height. Giving the ground velocity itself (air velocity plus wind) and the pitch avoids it."""
    east, north = wind_mps
    heading, gamma = math.radians(s.heading_deg), math.radians(s.gamma_deg)
    horizontal = s.airspeed_mps * math.cos(gamma)
    fdm["ic/vw-mag-fps"] = mps_to_fps(math.hypot(east, north))
    fdm["ic/vw-dir-deg"] = math.degrees(math.atan2(east, north)) % 360.0
    fdm["ic/ve-fps"] = mps_to_fps(horizontal * math.sin(heading) + east)
    fdm["ic/vn-fps"] = mps_to_fps(horizontal * math.cos(heading) + north)
    fdm["ic/vd-fps"] = mps_to_fps(-s.airspeed_mps * math.sin(gamma))
    fdm["ic/theta-deg"] = s.gamma_deg + alpha_deg


class Airframe:
    """One JSBSim instance with an aircraft loaded, keeping the package's engines and systems reachable."""

    def __init__(self, name: str, dt: float = DEFAULT_DT):
        root = Path(jsbsim.get_default_root_dir())
        fdm = jsbsim.FGFDMExec(None)
        fdm.set_debug_level(0)
        folder = aircraft_dir(name)
        if not fdm.load_model_with_paths(name, str(folder), str(root / "engine"), str(folder / "systems")):
            raise AircraftError(f"JSBSim could not load aircraft {name!r}")
        fdm.set_dt(dt)
        self.fdm, self.name, self.dt = fdm, name, dt
        manager = fdm.get_property_manager()
        self._state = tuple(manager.get_node(p) for p in _STATE_PROPERTIES)
        self._readers = tuple(node.get_double_value for node in self._state)
        self._air = tuple(manager.get_node(p) for p in ("atmosphere/wind-down-fps", "atmosphere/wind-east-fps",
                                                         "atmosphere/wind-north-fps"))
        self._controls = tuple(manager.get_node(p) for p in ("fcs/aileron-cmd-norm", "fcs/rudder-cmd-norm",
                                                              "fcs/elevator-cmd-norm"))
        self._commands = tuple(manager.get_node(p) for p in ("ap/bank-cmd-rad", "ap/airspeed-cmd-mps"))
        self._path_writers = tuple(manager.get_node(f"ap/guide/{p}").set_double_value for p in _PATH_PROPERTIES)

    # --- stepping and reading ------------------------------------------------------------------------
    def run(self, steps: int = 1) -> None:
        """``steps`` JSBSim steps (the inner loops run in each)."""
        run = self.fdm.run
        for _ in range(steps):
            run()

    @property
    def time_s(self) -> float:
        return self._state[0].get_double_value()

    def state(self) -> State:
        """The flight state now, in SI. Read through bound node readers into ``State._make`` (no keyword
        handling): it runs every step, and that halves its cost."""
        t, lat, lon, h, v, hdot, phi, theta, psi, beta, alpha, ve, vn, p, thetadot = self._readers
        return _make_state((t(), lat(), lon(), h() * FT, v() * FPS, hdot() * FPS, phi(), theta(), psi(), beta(),
                            alpha(), ve() * FPS, vn() * FPS, p(), thetadot()))

    def height_m(self) -> float:
        return self._state[3].get_double_value() * FT

    def accelerations(self) -> tuple[float, float, float]:
        """Body accelerations udot, wdot (ft/s^2, as the trim residuals use them) and pitch acceleration qdot."""
        fdm = self.fdm
        return (fdm["accelerations/udot-ft_sec2"], fdm["accelerations/wdot-ft_sec2"],
                fdm["accelerations/qdot-rad_sec2"])

    def wing(self, height_m: float) -> tuple[float, float, float]:
        """(weight N, wing area m^2, air density kg/m^3 at this height above the default field)."""
        fdm = self.fdm
        fdm["ic/h-agl-ft"] = m_to_ft(height_m)
        fdm.run_ic()
        return (fdm["inertia/weight-lbs"] * LBF, fdm["metrics/Sw-sqft"] * FT2,
                fdm["atmosphere/rho-slugs_ft3"] * SLUG_FT3)

    # --- writing -------------------------------------------------------------------------------------
    def set_controls(self, aileron: float, rudder: float, elevator: float) -> None:
        """Surface commands in [-1, 1]: +aileron rolls right, -rudder opposes +sideslip, +elevator is nose down."""
        a, r, e = self._controls
        a.set_double_value(aileron)
        r.set_double_value(rudder)
        e.set_double_value(elevator)

    def engage(self, gains: InnerGains, elevator_trim: float, pitch_trim_rad: float,
               guidance: GuidanceGains | None = None) -> None:
        """Hand the surfaces to the inner loops (``aircraft/systems/inner-loops.xml``, run by JSBSim at every
        step) with the aircraft's gains, around the trimmed elevator and pitch; from here on ``command`` steers.
        With ``guidance`` gains, JSBSim's guidance law (``aircraft/systems/path-following.xml``) writes the bank
        command at every step, and ``follow`` steers instead."""
        self._write_gains(gains)
        fdm = self.fdm
        fdm["ap/elevator-trim"], fdm["ap/pitch-trim-rad"] = elevator_trim, pitch_trim_rad
        fdm["ap/engaged"] = 1.0
        if guidance is not None:
            self._write_gains(guidance)
            fdm["ap/guide/gravity-mps2"] = G
            fdm["ap/guide/engaged"] = 1.0

    def _write_gains(self, gains: InnerGains | GuidanceGains) -> None:
        """Each gain to its property ``ap/gain/<field name>`` (the names of ``params.toml``)."""
        for gain in fields(gains):
            self.fdm[f"ap/gain/{gain.name}"] = getattr(gains, gain.name)

    def command(self, bank_rad: float, airspeed_mps: float) -> None:
        """The inner loops' commands: bank (positive right) and true airspeed. JSBSim keeps them."""
        bank, airspeed = self._commands
        bank.set_double_value(bank_rad)
        airspeed.set_double_value(airspeed_mps)

    def follow(self, path: PathAhead, airspeed_mps: float, velocity_error: complex = 0j) -> None:
        """Follow ``path`` (JSBSim's guidance law, engaged by ``engage``) at this true airspeed until the next
        call: its geometry as seen now, with what the law needs of it worked out once here (the tangent's
        components, the course's turn per metre flown along it), and the displacement since now zeroed. The law
        flies on JSBSim's own velocity plus ``velocity_error`` (the GPS's, measured less true, held until the
        next fix), so that it steers on what the sensors measure."""
        values = (path.course_rad, path.tangent.real, path.tangent.imag, path.curvature,
                  path.curvature / max(1.0 - path.curvature * path.cross_track, 0.2), path.cross_track,
                  velocity_error.real, velocity_error.imag, path.drift.real, path.drift.imag,
                  path.bank_limit_rad, 0.0, 0.0)
        for write, value in zip(self._path_writers, values):        # bound writers: no lookup per value
            write(value)
        self._commands[1].set_double_value(airspeed_mps)

    def set_air(self, updraft_mps: float, wind_east_mps: float = 0.0, wind_north_mps: float = 0.0) -> None:
        """The air motion at the aircraft, updraft positive up (JSBSim's wind-down is negative for rising air).
        JSBSim keeps the values: set them every step."""
        down, east, north = self._air
        down.set_double_value(-mps_to_fps(updraft_mps))
        east.set_double_value(mps_to_fps(wind_east_mps))
        north.set_double_value(mps_to_fps(wind_north_mps))

    def set_updraft(self, updraft_mps: float) -> None:
        """The updraft alone, for the flight loop: JSBSim keeps the horizontal wind that ``set_air`` wrote."""
        self._air[0].set_double_value(-mps_to_fps(updraft_mps))

    def start(self, s: InitialState, alpha_deg: float | None = None, wind_mps: tuple[float, float] = (0.0, 0.0)) -> None:
        """Write the initial conditions (SI in, JSBSim units out) and run_ic(). In a wind (east, north), the
        aircraft starts moving with the air: its airspeed is ``s.airspeed_mps`` relative to the moving air."""
        fdm = self.fdm
        values = {
            "ic/lat-geod-deg": s.lat_deg, "ic/long-gc-deg": s.lon_deg,
            "ic/terrain-elevation-ft": m_to_ft(s.terrain_m), "ic/h-agl-ft": m_to_ft(s.height_m),
            "ic/psi-true-deg": s.heading_deg, "ic/vt-fps": mps_to_fps(s.airspeed_mps),
            "ic/gamma-deg": s.gamma_deg, "ic/phi-deg": s.bank_deg,
        }
        if alpha_deg is not None:
            values["ic/alpha-deg"] = alpha_deg
        for key, value in values.items():
            fdm[key] = value
        if wind_mps != (0.0, 0.0):
            _moving_with_the_air(fdm, s, alpha_deg or 0.0, wind_mps)
        if s.bank_deg:
            rate = G * math.tan(math.radians(s.bank_deg)) / s.airspeed_mps      # coordinated turn rate
            phi, theta = math.radians(s.bank_deg), math.radians(s.gamma_deg + (alpha_deg or 0.0))
            fdm["ic/p-rad_sec"] = -rate * math.sin(theta)
            fdm["ic/q-rad_sec"] = rate * math.sin(phi) * math.cos(theta)
            fdm["ic/r-rad_sec"] = rate * math.cos(phi) * math.cos(theta)
        fdm.run_ic()
