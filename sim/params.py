"""Per-aircraft autopilot parameters (in the spirit of ArduPilot's parameter tables). Each parameter is declared
once, here: its name (ending with its unit), its unit, the range it must lie in and a one-line note, as the
metadata of its dataclass field. Each aircraft's ``aircraft/<name>/params.toml`` gives the values only:

    [inner]
    bank_kp_per_rad = 2.0       # crisp bank on a 60 deg/s airframe

An aircraft without the file, a file missing a parameter, naming one not declared here, or giving a value out of
its range is a clear one-line error — never a silent fall-back to another aircraft's gains. The inner loops' and
the guidance law's gains (``JSBSIM_SECTIONS``) are written to JSBSim as ``ap/gain/<name>``, the properties of
``aircraft/systems/*.xml``.
"""
from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields
from pathlib import Path

from planner import AircraftError, aircraft_folder


def parameter(unit: str, low: float, high: float, note: str):
    """A parameter's declaration: its unit, its range [low, high] and its tuning note."""
    return field(metadata={"unit": unit, "range": (low, high), "note": note})


@dataclass(frozen=True)
class InnerGains:
    """Gains of the three inner loops (bank by aileron, sideslip by rudder, airspeed by pitch)."""

    bank_kp_per_rad: float = parameter("aileron/rad", 0.2, 20.0, "aileron per rad of bank error; too high rocks the wings")
    bank_ki_per_rad_s: float = parameter("aileron/(rad s)", 0.0, 5.0, "aileron per rad.s of bank error: removes the "
                                         "steady error a turn leaves")
    bank_kd_per_rad_s: float = parameter("aileron s/rad", 0.0, 10.0, "aileron per rad/s of roll rate: damps the bank "
                                         "response")
    bank_integral_limit: float = parameter("aileron", 0.0, 1.0, "aileron the bank integrator may hold")
    slip_kp_per_rad: float = parameter("rudder/rad", 0.0, 50.0, "rudder per rad of sideslip")
    slip_ki_per_rad_s: float = parameter("rudder/(rad s)", 0.0, 50.0, "rudder per rad.s of sideslip")
    aileron_rudder_mix: float = parameter("rudder/aileron", -1.0, 1.0, "rudder per unit aileron, negative against "
                                          "the ailerons' adverse yaw")
    speed_kp_rad_per_mps: float = parameter("rad/(m/s)", 0.0, 0.5, "pitch command per m/s of airspeed error (outer, "
                                            "slow loop)")
    speed_ki_rad_per_m: float = parameter("rad/m", 0.0, 0.5, "pitch command per m of integrated airspeed error")
    pitch_kp_per_rad: float = parameter("elevator/rad", 0.1, 10.0, "elevator per rad of pitch error (inner loop of "
                                        "the airspeed cascade)")
    pitch_kd_per_rad_s: float = parameter("elevator s/rad", 0.0, 5.0, "elevator per rad/s of pitch-angle rate (not "
                                          "body q: q != 0 in a turn); damps the phugoid")


@dataclass(frozen=True)
class GuidanceGains:
    """Gains of the path-following law."""

    approach_distance_m: float = parameter("m", 5.0, 500.0, "L: cross-track error at which the intercept angle is "
                                           "45 deg")
    course_gain_per_s: float = parameter("1/s", 0.05, 3.0, "K: lateral acceleration per (m/s x rad) of course error")


@dataclass(frozen=True)
class ThermalGains:
    """Circling a thermal and deciding to leave it."""

    bank_deg: float = parameter("deg", 10.0, 60.0, "circling bank")
    settle_s: float = parameter("s", 0.0, 120.0, "climb is not judged during the first seconds of circling")
    weak_climb_mps: float = parameter("m/s", 0.0, 2.0, "a filtered climb below this for weak_time_s leaves the "
                                      "thermal")
    weak_time_s: float = parameter("s", 1.0, 300.0, "how long the climb may stay weak")
    climb_filter_s: float = parameter("s", 0.5, 60.0, "time constant of the climb-rate filter")
    max_time_s: float = parameter("s", 60.0, 7200.0, "leave whatever happens after this long")


@dataclass(frozen=True)
class SensorNoise:
    """Noise of what the autopilot measures (``sim.sensors``): one standard deviation of each."""

    gps_error_m: float = parameter("m", 0.0, 20.0, "GPS position error (Gauss-Markov, per axis): about 1 m for a "
                                   "u-blox M8 with SBAS")
    gps_correlation_s: float = parameter("s", 1.0, 3600.0, "its correlation time: the GPS error wanders over about "
                                         "a minute")
    gps_velocity_noise_mps: float = parameter("m/s", 0.0, 2.0, "GPS velocity noise (white), per axis and fix")
    airspeed_noise_mps: float = parameter("m/s", 0.0, 5.0, "pitot-static airspeed noise (white) per 10 Hz reading "
                                          "(0.3 m/s per 40 Hz reading: the same noise density)")
    vario_noise_mps: float = parameter("m/s", 0.0, 5.0, "total-energy variometer noise (white) per 10 Hz reading "
                                       "(0.3 m/s per 40 Hz reading: the same noise density)")
    wind_filter_s: float = parameter("s", 1.0, 600.0, "time constant of the wind estimate (ground minus air "
                                     "velocity): about two circles, so it averages over a circle")


@dataclass(frozen=True)
class CentringGains:
    """Finding and centring a thermal (``sim.centring``, ``sim.thermalling``): the EKF's priors and noises, the
    search pattern's bounds, and the bank allowed for centring corrections."""

    ekf_hz: float = parameter("Hz", 1.0, 60.0, "EKF updates per second, fed the netto vario averaged since the last "
                              "one (ArduSoar runs at the vario rate)")
    initial_radius_m: float = parameter("m", 5.0, 500.0, "prior thermal radius R (Gaussian model of the EKF)")
    initial_radius_sd_m: float = parameter("m", 1.0, 500.0, "prior radius uncertainty")
    initial_centre_sd_m: float = parameter("m", 1.0, 1000.0, "prior uncertainty of the forecast centre, per axis")
    initial_strength_sd_mps: float = parameter("m/s", 0.01, 10.0, "prior strength uncertainty")
    min_radius_m: float = parameter("m", 1.0, 500.0, "R is kept above this (ArduPilot: 40 m for its full-size "
                                    "gliders)")
    strength_walk_mps: float = parameter("m/s/sqrt(s)", 0.0, 1.0, "process noise of W per sqrt(s): the thermal "
                                         "changes with height")
    radius_walk_m: float = parameter("m/sqrt(s)", 0.0, 10.0, "process noise of R per sqrt(s)")
    centre_walk_m: float = parameter("m/sqrt(s)", 0.0, 10.0, "process noise of the centre per sqrt(s): the drift "
                                     "model's error")
    measurement_noise_mps: float = parameter("m/s", 0.01, 5.0, "netto noise plus the Gaussian model's misfit to "
                                             "Allen's profile")
    found_netto_mps: float = parameter("m/s", 0.0, 5.0, "a thermal is found where the filtered netto exceeds this "
                                       "(ArduSoar enters at 0.7)")
    netto_filter_s: float = parameter("s", 0.1, 30.0, "time constant of the netto filter that finds the thermal")
    search_radius_m: float = parameter("m", 10.0, 5000.0, "the search spiral ends this far from the forecast centre")
    search_spacing_m: float = parameter("m", 5.0, 1000.0, "between its turns: about twice a thermal core's radius "
                                        "at which lift is felt")
    search_time_s: float = parameter("s", 10.0, 3600.0, "the search gives up after this long")
    max_bank_deg: float = parameter("deg", 10.0, 60.0, "bank allowed on the circle: the circling bank plus room to "
                                    "stay centred in wind")


@dataclass(frozen=True)
class SafetyVolume:
    """The separation two gliders must keep (``sim.separation``): being inside both distances at once is a loss of
    separation. A scenario's ``[safety]`` table overrides them (``Scenario.separation_m``)."""

    separation_horizontal_m: float = parameter("m", 5.0, 1000.0, "horizontal distance: EUROCONTROL's near mid-air "
                                               "collision volume is 150 m (full-size), small UAVs use about 50 m")
    separation_vertical_m: float = parameter("m", 2.0, 300.0, "vertical distance: 30 m full-size (EUROCONTROL), about "
                                             "15 m for small UAVs")


@dataclass(frozen=True)
class AircraftParams:
    inner: InnerGains
    guidance: GuidanceGains
    thermal: ThermalGains
    sensors: SensorNoise
    centring: CentringGains
    safety: SafetyVolume


SECTIONS = {"inner": InnerGains, "guidance": GuidanceGains, "thermal": ThermalGains, "sensors": SensorNoise,
            "centring": CentringGains, "safety": SafetyVolume}
#: the sections whose gains JSBSim's systems read, as ``ap/gain/<name>``
JSBSIM_SECTIONS = ("inner", "guidance")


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
        raise AircraftError(f"{path}: not valid TOML ({' '.join(str(exc).split())})") from None
    unknown = sorted(set(doc) - set(SECTIONS))
    if unknown:
        raise AircraftError(f"{path}: [{unknown[0]}] is not a parameter section (known: {', '.join(SECTIONS)})")
    return AircraftParams(**{name: _section(path, name, kind, doc.get(name, {})) for name, kind in SECTIONS.items()})


def _section(path: Path, name: str, kind: type, table):
    if not isinstance(table, dict):
        raise AircraftError(f"{path}: {name} = {table!r:.60} must be a table [{name}]")
    declared = {f.name: f for f in fields(kind)}
    for key in table:
        if key not in declared:
            raise AircraftError(f"{path}: {name}.{key} is not a parameter of [{name}] "
                                f"(known: {', '.join(declared)})")
    return kind(**{key: _value(path, f"{name}.{key}", table.get(key), spec.metadata)
                   for key, spec in declared.items()})


def _value(path: Path, where: str, value, declared) -> float:
    lo, hi = declared["range"]
    if value is None:
        raise AircraftError(f"{path}: {where} is missing ({declared['note']}; {declared['unit']}, in [{lo:g}, {hi:g}])")
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise AircraftError(f"{path}: {where} = {value!r:.60} must be a finite number ({declared['unit']})")
    if not lo <= value <= hi:
        raise AircraftError(f"{path}: {where} = {value!r} is outside its range [{lo:g}, {hi:g}] {declared['unit']}")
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
