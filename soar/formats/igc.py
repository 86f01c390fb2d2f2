"""IGC flight recorder files (``DIR/igc/<glider>.igc``), written and read with aerofiles.

Why IGC: it is what SeeYou, XCSoar, WeGlide and Google Earth (via converters) open. Choices made here:

- **Rate**: IGC times are whole UTC seconds, so the 10 Hz track is resampled to 1 Hz (linear interpolation in
  latitude, longitude and altitude at every whole second the track spans). Higher rates would need the TDS
  extension, which few viewers honour.
- **Precision**: a B record holds thousandths of a minute (1.85 m in latitude). The IGC specification's
  I-record extensions ``LAD`` and ``LOD`` ("last places of decimal minutes") carry further digits; aerofiles
  writes and reads extensions generically, so each fix carries two more digits of minutes (1.9 cm), the main
  body holding the *truncated* value as the specification requires. Readers that ignore LAD/LOD still get the
  position to 1.85 m; ``read_igc_fixes`` applies them.
- **Date and time**: the simulator has no clock, so runs stay reproducible with a fixed epoch: the caller's
  ``date`` (``DEFAULT_DATE``, 2000-01-01, unless the scenario gives one) and ``start_time_s`` (seconds after
  midnight UTC of the track's t = 0; default noon). The task declaration carries the same date and time.
- **Altitudes**: whole metres (the format's unit). GNSS altitude is the origin elevation plus the height above
  ground; the simulation flies a standard atmosphere with the altimeter at 1013.25 hPa over a sea-level datum,
  so the caller passes the same numbers as pressure altitude unless it has a better model.
"""
from __future__ import annotations

import datetime
import math
from pathlib import Path

import numpy as np
from aerofiles.igc import Reader, Writer

DEFAULT_DATE = datetime.date(2000, 1, 1)
DEFAULT_START_TIME_S = 12 * 3600.0
EXTRA_DIGITS = 2                       # LAD/LOD: 1e-5 minute = 1.9 cm in latitude
MANUFACTURER = "XXX"                   # the IGC code for loggers that are not IGC-approved
EXTENSIONS = [("LAD", EXTRA_DIGITS), ("LOD", EXTRA_DIGITS)]


def split_coordinate(value: float) -> tuple[float, int]:
    """Split degrees into the truncated thousandth-minute value for the B record and the extra digits.

    The B record's coordinate must be truncated (not rounded) for LAD/LOD to add to it; aerofiles rounds what
    it is given, so it is handed a value already on the thousandth-minute grid.
    """
    scale = 1000 * 10 ** EXTRA_DIGITS
    units = round(abs(value) * 60.0 * scale)        # of 1e-5 minute
    degrees, rest = divmod(units, 60 * scale)
    milli, extra = divmod(rest, 10 ** EXTRA_DIGITS)
    body = degrees + milli / 60000.0
    return math.copysign(body, value) if value else 0.0, int(extra)


def resample_1hz(times_s: np.ndarray, *columns: np.ndarray) -> tuple[np.ndarray, ...]:
    """Every whole second inside the track, and each column interpolated linearly there."""
    t = np.asarray(times_s, dtype=float)
    seconds = np.arange(math.ceil(t[0]), math.floor(t[-1]) + 1, dtype=float)
    return (seconds, *(np.interp(seconds, t, np.asarray(c, dtype=float)) for c in columns))


def _time_of_day(date: datetime.date, start_time_s: float, t: float) -> datetime.time:
    moment = datetime.datetime.combine(date, datetime.time()) + datetime.timedelta(seconds=start_time_s + t)
    return moment.time()


def _declaration(writer: Writer, date: datetime.date, start_time_s: float,
                 task: list[tuple[str, float, float]]) -> None:
    """C records: takeoff and start at the first task point, the turnpoints, finish and landing at the last."""
    declared = datetime.datetime.combine(date, datetime.time()) + datetime.timedelta(seconds=start_time_s)
    writer.write_task_metadata(declared, flight_date=date, task_number=1, turnpoints=max(len(task) - 2, 0))
    (first, *turns, last) = task
    points = [(first[1], first[2], "TAKEOFF " + first[0]), (first[1], first[2], "START " + first[0])]
    points += [(lat, lon, f"TURN {name}") for name, lat, lon in turns]
    points += [(last[1], last[2], "FINISH " + last[0]), (last[1], last[2], "LANDING " + last[0])]
    writer.write_task_points(points)


def write_igc(path, *, glider_id: str, aircraft: str, date: datetime.date = DEFAULT_DATE,
              start_time_s: float = DEFAULT_START_TIME_S, times_s, lat_deg, lon_deg, pressure_alt_m, gnss_alt_m,
              task: list[tuple[str, float, float]]) -> Path:
    """Write one glider's flight as an IGC file.

    Parameters
    ----------
    path : where to write (parents are created).
    glider_id, aircraft : the glider's id (HFGID, competition id) and the aircraft model (HFGTY).
    date, start_time_s : UTC date and seconds after midnight of t = 0 (fixed by default: reproducible runs).
    times_s, lat_deg, lon_deg, pressure_alt_m, gnss_alt_m : the track (any rate; resampled to 1 Hz).
    task : ``(name, lat, lon)`` from start through the waypoints to the goal, for the declaration.
    """
    if len(task) < 2:
        raise ValueError(f"an IGC task needs a start and a finish, got {len(task)} point(s)")
    seconds, lat, lon, p_alt, g_alt = resample_1hz(times_s, lat_deg, lon_deg, pressure_alt_m, gnss_alt_m)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "wb") as fp:
        writer = Writer(fp)
        writer.write_headers({
            "manufacturer_code": MANUFACTURER, "logger_id": "CSR", "date": date, "fix_accuracy": 1,
            "pilot": "autonomous", "glider_type": aircraft, "glider_id": glider_id, "competition_id": glider_id,
            "firmware_version": "coopsoar", "hardware_version": "simulation", "logger_type": "coopsoar,JSBSim",
            "gps_receiver": "coopsoar,simulated,12ch,max10000m", "pressure_sensor": "coopsoar,ISA,max10000m",
        })
        writer.write_fix_extensions(EXTENSIONS)
        _declaration(writer, date, start_time_s, task)
        for k, t in enumerate(seconds):
            (la, lad), (lo, lod) = split_coordinate(lat[k]), split_coordinate(lon[k])
            writer.write_fix(_time_of_day(date, start_time_s, t), latitude=la, longitude=lo, valid=True,
                             pressure_alt=round(float(p_alt[k])), gps_alt=round(float(g_alt[k])), extensions=[lad, lod])
    return path


def read_igc(path) -> dict:
    """The whole aerofiles parse of an IGC file (``header``, ``task``, ``fix_records`` with their errors)."""
    with open(path) as fp:
        return Reader().read(fp)


def _refine(value: float, extra: int) -> float:
    """Add the LAD/LOD digits to a B-record coordinate, away from zero (same hemisphere as the body)."""
    return math.copysign(abs(value) + extra / (10 ** EXTRA_DIGITS * 60000.0), value)


def read_igc_fixes(path, start_time_s: float = DEFAULT_START_TIME_S) -> dict[str, np.ndarray]:
    """The B records as arrays: ``t`` (s after ``start_time_s`` on the flight date), ``lat_deg``, ``lon_deg``
    (with LAD/LOD applied), ``pressure_alt_m``, ``gnss_alt_m``."""
    fixes = read_igc(path)["fix_records"][1]
    day0 = datetime.datetime.combine(fixes[0]["datetime"].date(), datetime.time()) if fixes else None
    out: dict[str, list] = {"t": [], "lat_deg": [], "lon_deg": [], "pressure_alt_m": [], "gnss_alt_m": []}
    for f in fixes:
        out["t"].append((f["datetime"].replace(tzinfo=None) - day0).total_seconds() - start_time_s)
        out["lat_deg"].append(_refine(f["lat"], f.get("LAD", 0)))
        out["lon_deg"].append(_refine(f["lon"], f.get("LOD", 0)))
        out["pressure_alt_m"].append(f["pressure_alt"])
        out["gnss_alt_m"].append(f["gps_alt"])
    return {k: np.asarray(v, dtype=float) for k, v in out.items()}


def task_points(scenario, sequence: list[str], glider_id: str, to_geodetic) -> list[tuple[str, float, float]]:
    """``(name, lat, lon)`` of a glider's start, its planned waypoints (VSP sequence) and its goal."""
    glider = next(g for g in scenario.gliders if g.id == glider_id)
    where = {p.id: p.at for p in (*scenario.interest_points, *scenario.thermals)} | {"goal": glider.goal}
    named = [(f"{glider_id}-start", glider.start)] + [(n, where[n]) for n in sequence]
    return [(name, *to_geodetic(float(x), float(y), 0.0)[:2]) for name, (x, y) in named]


def write_run_igc(out_dir, scenario, document: dict, tracks: dict[str, dict[str, np.ndarray]],
                  origin_elevation_m: float = 0.0, date: datetime.date = DEFAULT_DATE) -> list[Path]:
    """``DIR/igc/<glider>.igc`` for every flown glider of a run: the ``soar fly`` hook.

    ``tracks`` is ``sim.tracks.read_tracks`` (or the flights' records): ``t``, ``lat_deg``, ``lon_deg``,
    ``height_m``. Heights above ground become altitudes above the origin elevation.
    """
    from sim.geodesy import DEFAULT_ORIGIN, LocalFrame

    frame = LocalFrame(*(scenario.origin or DEFAULT_ORIGIN))
    sequences = {g["id"]: g["sequence"] for g in document["vsp"]["gliders"]}
    written = []
    for glider_id, track in tracks.items():
        altitude = origin_elevation_m + track["height_m"]
        written.append(write_igc(
            Path(out_dir) / "igc" / f"{glider_id}.igc", glider_id=glider_id, aircraft=scenario.aircraft,
            date=date, times_s=track["t"], lat_deg=track["lat_deg"], lon_deg=track["lon_deg"],
            pressure_alt_m=altitude, gnss_alt_m=altitude,
            task=task_points(scenario, sequences[glider_id], glider_id, frame.to_geodetic)))
    return written
