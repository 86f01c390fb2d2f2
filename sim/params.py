"""Per-aircraft autopilot parameters, read from ``aircraft/<name>/params.toml`` (in the spirit of ArduPilot's
parameter tables): each parameter has a value in the unit its name ends with, a range it must lie in, and a
one-line tuning note. An aircraft without the file, or a file missing a parameter, is a clear error — never a
silent fall-back to another aircraft's gains.

    [inner.bank_kp_per_rad]
    value = 2.0
    range = [0.5, 10.0]
    note = "aileron per rad of bank error; too high rocks the wings"
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, fields
from pathlib import Path

from planner.aircraft import aircraft_folder


class AircraftError(ValueError):
    """An aircraft that cannot be found or loaded, or whose parameters are missing or out of range."""


@dataclass(frozen=True)
class InnerGains:
    """Gains of the three inner loops (bank by aileron, sideslip by rudder, airspeed by pitch)."""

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


@dataclass(frozen=True)
class GuidanceGains:
    approach_distance_m: float      # L: cross-track error at which the intercept angle is 45 deg
    course_gain_per_s: float        # K: lateral acceleration per (m/s x rad) of course error


@dataclass(frozen=True)
class ThermalGains:
    bank_deg: float                 # circling bank
    settle_s: float                 # climb is not judged during the first seconds of circling
    weak_climb_mps: float           # below this filtered climb for weak_time_s the thermal is left
    weak_time_s: float
    climb_filter_s: float           # time constant of the climb-rate filter
    max_time_s: float               # leave whatever happens after this long


@dataclass(frozen=True)
class SensorNoise:
    """Noise of what the autopilot measures (``sim.sensors``): one standard deviation of each."""

    gps_error_m: float              # GPS position error, a slowly wandering (Gauss-Markov) error per axis
    gps_correlation_s: float        # its correlation time
    gps_velocity_noise_mps: float   # white, per axis and fix
    airspeed_noise_mps: float       # white, per reading
    vario_noise_mps: float          # white, per reading of the total-energy variometer
    wind_filter_s: float            # time constant of the wind estimate (ground minus air velocity)


@dataclass(frozen=True)
class CentringGains:
    """Finding and centring a thermal (``sim.centring``, ``sim.thermalling``): the EKF's priors and noises, the
    search pattern's bounds, and the bank allowed for centring corrections."""

    ekf_hz: float                   # EKF updates per second (fed the netto vario averaged since the last one)
    initial_radius_m: float         # prior thermal radius R (Gaussian model of the EKF)
    initial_radius_sd_m: float
    initial_centre_sd_m: float      # prior uncertainty of the forecast centre, per axis
    initial_strength_sd_mps: float
    min_radius_m: float             # R is kept above this (ArduPilot: 40 m for its full-size gliders)
    strength_walk_mps: float        # process noise, per square root of a second
    radius_walk_m: float
    centre_walk_m: float
    measurement_noise_mps: float    # netto noise plus the Gaussian model's misfit to the real updraft
    found_netto_mps: float          # a thermal is found where the filtered netto exceeds this
    netto_filter_s: float           # time constant of that filter
    search_radius_m: float          # the search spiral ends at this distance from the forecast centre
    search_spacing_m: float         # distance between its turns
    search_time_s: float            # and no later than this after it began
    max_bank_deg: float             # bank allowed on the circle (the circling bank plus room to correct in wind)


@dataclass(frozen=True)
class AircraftParams:
    inner: InnerGains
    guidance: GuidanceGains
    thermal: ThermalGains
    sensors: SensorNoise
    centring: CentringGains


SECTIONS = {"inner": InnerGains, "guidance": GuidanceGains, "thermal": ThermalGains, "sensors": SensorNoise,
            "centring": CentringGains}


def load_params(aircraft: str) -> AircraftParams:
    """The autopilot parameters of an aircraft (raises AircraftError naming what is missing or wrong)."""
    path = aircraft_folder(aircraft) / "params.toml"
    if not path.exists():
        raise AircraftError(f"aircraft {aircraft!r} has no autopilot parameters: {path} is missing "
                            f"(copy aircraft/coopsoar-uav/params.toml and tune it)")
    return read_params(path)


def read_params(path: Path) -> AircraftParams:
    """The parameters in one params.toml file (raises AircraftError naming the entry that is wrong)."""
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except (UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise AircraftError(f"{path}: not valid TOML ({exc})") from None
    unknown = sorted(set(doc) - set(SECTIONS))
    if unknown:
        raise AircraftError(f"{path}: [{unknown[0]}] is not a parameter section (known: {', '.join(SECTIONS)})")
    return AircraftParams(**{name: _section(path, name, kind, doc.get(name, {})) for name, kind in SECTIONS.items()})


def _section(path, name: str, kind, table: dict):
    wanted = [f.name for f in fields(kind)]
    for key in table:
        if key not in wanted:
            raise AircraftError(f"{path}: {name}.{key} is not a parameter of [{name}]")
    return kind(**{key: _value(path, f"{name}.{key}", table.get(key)) for key in wanted})


def _value(path, where: str, entry) -> float:
    if not isinstance(entry, dict) or not {"value", "range", "note"} <= set(entry):
        raise AircraftError(f"{path}: {where} is missing (needs value, range and note)")
    value, (lo, hi) = entry["value"], entry["range"]
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise AircraftError(f"{path}: {where}.value = {value!r} must be a finite number")
    if not lo <= value <= hi:
        raise AircraftError(f"{path}: {where}.value = {value!r} is outside its range [{lo}, {hi}]")
    return float(value)


def aircraft_dir(name: str) -> Path:
    """The folder holding ``name/name.xml``: our ``aircraft`` package. A JSBSim model flies under our autopilot
    only with our guidance law and inner loops in it (``<system file="path-following"/>`` and
    ``<system file="inner-loops"/>``, ``aircraft/systems/``), so a model shipped with JSBSim is copied there with
    those two lines added (as ``aircraft/sgs126`` is). Raises AircraftError."""
    ours = aircraft_folder(name)
    if (ours / f"{name}.xml").exists():
        return ours.parent
    raise AircraftError(f"aircraft {name!r} has no JSBSim model {ours / (name + '.xml')} (a model shipped with "
                        f"JSBSim flies here once copied there with <system file=\"path-following\"/> and "
                        f"<system file=\"inner-loops\"/> added)")


def check_flyable(aircraft: str) -> AircraftParams:
    """What ``soar fly`` needs of an aircraft, checked without starting JSBSim (``soar plan`` checks the same):
    our JSBSim model of it and valid autopilot parameters. Raises AircraftError."""
    aircraft_dir(aircraft)
    return load_params(aircraft)
