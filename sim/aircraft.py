"""Loading JSBSim aircraft — ours from the project's ``aircraft/`` folder, or JSBSim's shipped ones — and the
SI view of a flight's state. All unit conversion to and from JSBSim happens here (via ``sim.units``).
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

os.environ.setdefault("JSBSIM_DEBUG", "0")      # before the import: no banner
import jsbsim  # noqa: E402

from sim.units import FPS, FT, m_to_ft, mps_to_fps  # noqa: E402

from planner.aircraft_data import AIRCRAFT_DIR as PROJECT_AIRCRAFT  # noqa: E402
from planner.scenario import DEFAULT_AIRCRAFT  # noqa: E402

DEFAULT_DT = 1.0 / 120.0


class AircraftError(ValueError):
    """An aircraft that cannot be found or loaded."""


def aircraft_dir(name: str) -> Path:
    """The folder holding ``name.xml``: ours first, then JSBSim's shipped models."""
    ours = PROJECT_AIRCRAFT / name
    if (ours / f"{name}.xml").exists():
        return PROJECT_AIRCRAFT
    shipped = Path(jsbsim.get_default_root_dir()) / "aircraft"
    if (shipped / name / f"{name}.xml").exists():
        return shipped
    raise AircraftError(f"aircraft {name!r} is neither in {PROJECT_AIRCRAFT} nor shipped with JSBSim")


def new_fdm(name: str = DEFAULT_AIRCRAFT, dt: float = DEFAULT_DT) -> jsbsim.FGFDMExec:
    """A fresh JSBSim instance with the aircraft loaded, keeping the package's engines and systems reachable."""
    root = Path(jsbsim.get_default_root_dir())
    fdm = jsbsim.FGFDMExec(None)
    fdm.set_debug_level(0)
    if not fdm.load_model_with_paths(name, str(aircraft_dir(name)), str(root / "engine"), str(root / "systems")):
        raise AircraftError(f"JSBSim could not load aircraft {name!r}")
    fdm.set_dt(dt)
    return fdm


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


def set_initial_state(fdm, s: InitialState, alpha_deg: float | None = None) -> None:
    """Write the initial conditions (SI in, JSBSim units out) and run_ic()."""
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
    if s.bank_deg:
        rate = 9.80665 * math.tan(math.radians(s.bank_deg)) / s.airspeed_mps      # coordinated turn rate
        phi, theta = math.radians(s.bank_deg), math.radians(s.gamma_deg + (alpha_deg or 0.0))
        fdm["ic/p-rad_sec"] = -rate * math.sin(theta)
        fdm["ic/q-rad_sec"] = rate * math.sin(phi) * math.cos(theta)
        fdm["ic/r-rad_sec"] = rate * math.cos(phi) * math.cos(theta)
    fdm.run_ic()


def property_nodes(fdm, *names: str) -> tuple:
    """JSBSim property nodes for the names: writing through a node costs 0.06 us where ``fdm[name] = value``
    costs 0.38 us, which adds up in a 120 Hz loop. Callers keep the nodes as long as they keep the fdm."""
    manager = fdm.get_property_manager()
    return tuple(manager.get_node(name) for name in names)


class AirWriter:
    """Writes the air motion at the aircraft every step: updraft positive up (JSBSim's wind-down is negative
    for rising air) and the horizontal wind."""

    def __init__(self, fdm):
        self.down, self.east, self.north = property_nodes(fdm, "atmosphere/wind-down-fps", "atmosphere/wind-east-fps",
                                                          "atmosphere/wind-north-fps")

    def set(self, updraft_mps: float, wind_east_mps: float = 0.0, wind_north_mps: float = 0.0) -> None:
        self.down.set_double_value(-mps_to_fps(updraft_mps))
        self.east.set_double_value(mps_to_fps(wind_east_mps))
        self.north.set_double_value(mps_to_fps(wind_north_mps))


def set_air(fdm, updraft_mps: float, wind_east_mps: float = 0.0, wind_north_mps: float = 0.0) -> None:
    """One-off ``AirWriter.set`` (loops should keep an AirWriter)."""
    AirWriter(fdm).set(updraft_mps, wind_east_mps, wind_north_mps)


@dataclass(frozen=True)
class State:
    """The SI state the harness uses (x east, y north measured from the initial position by the caller)."""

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


def read_state(fdm) -> State:
    return State(
        t=fdm["simulation/sim-time-sec"],
        lat_deg=fdm["position/lat-geod-deg"], lon_deg=fdm["position/long-gc-deg"],
        height_m=fdm["position/h-agl-ft"] * FT,
        airspeed_mps=fdm["velocities/vtrue-fps"] * FPS,
        climb_mps=fdm["velocities/h-dot-fps"] * FPS,
        bank_rad=fdm["attitude/phi-rad"], pitch_rad=fdm["attitude/theta-rad"], heading_rad=fdm["attitude/psi-rad"],
        sideslip_rad=fdm["aero/beta-rad"], alpha_rad=fdm["aero/alpha-rad"],
        v_east_mps=fdm["velocities/v-east-fps"] * FPS, v_north_mps=fdm["velocities/v-north-fps"] * FPS,
    )

