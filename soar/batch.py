"""Headless batches (``soar batch``): a sweep file varies a base scenario at random; every run plans and flies
one derived scenario and returns its summary rows. One code path serves a local process pool, a Dask cluster
(``--scheduler``) and a Dask LocalCluster (``--dask-local``): each executor gets the same task function.

Each run has a stable id (sweep, scenario, aircraft, energy model, way of flying, sample, seed) and a folder
``DIR/<run-id>/`` holding its derived scenario (``soar fly`` on it reproduces the run exactly) and its
recordings. Every row also carries the run's key, a digest of what the run computes (the derived scenario, the
aircraft's files, the seed, the way of flying and BATCH_FORMAT): the same command after a change to the sweep
or its scenarios flies again exactly the runs whose key changed, and says so. ``DIR/results.parquet`` (CSV when
pyarrow is missing) is rewritten atomically as each run finishes, so an interrupted batch keeps every finished
row and the same command completes the rest. A failing run becomes a row with its error; the same command
runs the error rows again (RETRIED_OUTCOMES), and ``soar batch`` exits 5 while any remain. An infeasible run is
a result (outcome ``infeasible``), kept like a flight. ``DIR/batch.json`` names the folder's sweep: another
sweep is refused unless ``overwrite``, and a lock refuses a second batch while one runs. Pool workers die with
the batch (PR_SET_PDEATHSIG), and Ctrl-C or SIGTERM ends them.
"""
from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import re
import shutil
import signal
import sys
import time
import tomllib
import traceback
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from planner import ENERGY_MODELS, NAME_PATTERN, NAME_RULE, THERMAL_DEFAULTS, InfeasibleScenario, ScenarioError, Table
from sim.params import AircraftError, aircraft_dir, check_flyable
from soar.formats.cup import load_scenario, resolve_names
from soar.locks import locked
from soar.summary import RunSummary, percent_error

SWEEP_KEYS = {"name", "base", "scenarios", "samples", "seed", "aircraft", "energy_model", "replan", "share_thermals"}
MAX_RUNS = 10_000           # runs per sweep (samples x scenarios x aircraft x models): each writes a folder first
#: A re-run of a batch keeps every finished row and runs again those whose row is an error (the cause may be gone).
RETRIED_OUTCOMES = {"error"}
#: The meaning of a run's row: part of every run's key, so a soar that computes rows differently flies them again.
BATCH_FORMAT = 1
MANIFEST = "batch.json"       # the folder's sweep and every run folder it made
LOCK = ".batch.lock"          # held (flock) while a batch writes into the folder
VARY_KEYS = {"thermal_strength_scale", "thermal_jitter_m", "interest_point_jitter_m", "wind_speed_mps",
             "wind_from_deg", "start_height_offset_m"}
#: Variations of the actual air only (the forecast, which the planner sees, stays the base scenario's): each draws
#: the air the flight meets, written into the derived scenario's ``actual`` tables.
ACTUAL_AIR_KEYS = {"thermal_position_error_m", "thermal_strength_error", "thermal_missing_probability",
                   "wind_error_mps", "wind_direction_error_deg"}
VARY_KEYS |= ACTUAL_AIR_KEYS


@dataclass(frozen=True)
class Task:
    run_id: str
    scenario_path: str           # the derived scenario, saved in the run's folder
    variation: dict
    record: str                  # none | mcap | all
    folder: str
    seed: int = 0                # the sensors' noise (soar fly --seed reproduces the run)
    replan: bool = True
    share_thermals: bool = True
    key: str = ""                # digest of what the run computes (run_key)


# --- sweep file ------------------------------------------------------------------------------------------
def load_sweep(path: str | Path) -> dict:
    """Parse and check a sweep file (ScenarioError naming file, field and value on bad input)."""
    path = Path(path)
    try:
        doc = tomllib.loads(path.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ScenarioError(path, "file", str(path), "not UTF-8 text") from None
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ScenarioError(path, "file", str(path), f"cannot be read ({exc})") from None
    if not isinstance(doc.get("vary", {}), dict):
        raise ScenarioError(path, "vary", doc["vary"], "must be a table ([vary])")
    for key in doc:
        if key not in ("sweep", "vary"):
            raise ScenarioError(path, key, doc[key], "unknown table (expected [sweep] and [vary])")
    t = Table(path, "sweep", doc.get("sweep", {}), SWEEP_KEYS)
    sweep = t.data
    if ("base" in sweep) == ("scenarios" in sweep):
        raise ScenarioError(path, "sweep.base|scenarios", None, "give exactly one of base and scenarios")
    files = [sweep["base"]] if "base" in sweep else sweep["scenarios"]
    if not isinstance(files, list) or not files or not all(isinstance(f, str) and f and "\x00" not in f
                                                            for f in files):
        raise ScenarioError(path, "sweep.scenarios", files, "must be a list of scenario paths")
    scenarios = [(path.parent / f).resolve() for f in files]
    _once_each(path, "sweep.scenarios", scenarios)
    for f in scenarios:
        load_scenario(f)                                   # a bad base is a bad input, not a failed run
    aircraft = sweep.get("aircraft", [None])
    if not isinstance(aircraft, list) or not aircraft or not all(a is None or isinstance(a, str) for a in aircraft):
        raise ScenarioError(path, "sweep.aircraft", aircraft, "must be a non-empty list of aircraft names")
    _once_each(path, "sweep.aircraft", aircraft)
    for k, plane in enumerate(aircraft):
        if plane is not None:
            if not NAME_PATTERN.fullmatch(plane):
                raise ScenarioError(path, f"sweep.aircraft[{k}]", plane, NAME_RULE)
            try:
                check_flyable(plane)
            except AircraftError as exc:
                raise ScenarioError(path, f"sweep.aircraft[{k}]", plane, str(exc)) from None
    models = sweep.get("energy_model", [None])
    if not isinstance(models, list) or not models or not all(m is None or m in ENERGY_MODELS for m in models):
        raise ScenarioError(path, "sweep.energy_model", models, f"must be a list of {', '.join(ENERGY_MODELS)}")
    _once_each(path, "sweep.energy_model", models)
    modes = _flight_modes(t)
    samples = t.number("samples", minimum=1)
    if samples != int(samples):
        t.fail("samples", "must be a whole number")
    runs = int(samples) * len(scenarios) * len(aircraft) * len(models) * len(modes)
    if runs > MAX_RUNS:
        t.fail("samples", f"gives {runs} runs ({len(scenarios)} scenario(s) x {len(aircraft)} aircraft x "
                          f"{len(models)} energy model(s)): at most {MAX_RUNS} runs per sweep")
    seed = t.number("seed", default=0.0)
    if seed != int(seed) or not 0 <= seed < 2 ** 63:
        t.fail("seed", "must be a whole number in [0, 2^63)")
    name = t.text("name")
    if not NAME_PATTERN.fullmatch(name):
        t.fail("name", NAME_RULE)
    vary = {}
    for key, spec in doc.get("vary", {}).items():
        vary[key] = _distribution(path, key, spec)
    return {"name": name, "scenarios": scenarios, "labels": _scenario_labels(path, scenarios), "samples": int(samples),
            "seed": int(seed), "aircraft": aircraft, "energy_model": models, "modes": modes, "vary": vary}


def _once_each(path: Path, field: str, values: list) -> None:
    """A list entry given twice would be two runs of one id (one folder, one flight, two rows): refused."""
    for k, value in enumerate(values):
        if value in values[:k]:
            raise ScenarioError(path, f"{field}[{k}]", str(value), "is given twice")


def _scenario_labels(path: Path, scenarios: list[Path]) -> list[str]:
    """Each scenario's part of its runs' ids: the file's stem, or, where two files share a stem (a/s.toml and
    b/s.toml), its path below the files' common folder (a_s, b_s)."""
    stems = [f.stem for f in scenarios]
    if len(set(stems)) < len(stems):
        common = Path(os.path.commonpath(scenarios))
        stems = ["_".join(f.relative_to(common).with_suffix("").parts) for f in scenarios]
    labels = [re.sub(r"[^A-Za-z0-9._-]", "_", stem) for stem in stems]
    for k, label in enumerate(labels):
        if label in labels[:k]:
            raise ScenarioError(path, f"sweep.scenarios[{k}]", str(scenarios[k]),
                                f"gives its runs the name {label!r} of another file's runs: rename one of them")
    return labels


def _flight_modes(t: Table) -> list[tuple[bool, bool]]:
    """(replan, share_thermals) of every way each sample is flown: ``replan = [true, false]`` flies it both
    ways, ``share_thermals`` likewise (without replanning sharing changes nothing, so it is flown once)."""
    flags = {}
    for key in ("replan", "share_thermals"):
        value = t.data.get(key, [True])
        if not isinstance(value, list) or not value or not all(isinstance(v, bool) for v in value):
            t.fail(key, "must be a list of true and false")
        flags[key] = list(dict.fromkeys(value))
    return list(dict.fromkeys((r, s and r) for r in flags["replan"] for s in flags["share_thermals"]))


def _mode_label(replan: bool, share: bool, modes: list) -> str:
    if len(modes) == 1:
        return ""
    return "-noreplan" if not replan else "-shared" if share else "-alone"


def _distribution(path: Path, key: str, spec) -> tuple[str, float, float]:
    where = f"vary.{key}"
    if key not in VARY_KEYS:
        raise ScenarioError(path, where, spec, f"unknown variation (known: {', '.join(sorted(VARY_KEYS))})")
    if not isinstance(spec, dict) or len(spec) != 1 or next(iter(spec)) not in ("uniform", "normal"):
        raise ScenarioError(path, where, spec, "must be { uniform = [lo, hi] } or { normal = [mean, sd] }")
    kind, values = next(iter(spec.items()))
    if (not isinstance(values, list) or len(values) != 2
            or not all(isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v) for v in values)):
        raise ScenarioError(path, f"{where}.{kind}", values, "must be two finite numbers")
    if kind == "uniform" and values[0] > values[1] or kind == "normal" and values[1] < 0:
        raise ScenarioError(path, f"{where}.{kind}", values, "needs lo <= hi (uniform) or sd >= 0 (normal)")
    if key.endswith("_probability") and not (kind == "uniform" and 0.0 <= values[0] and values[1] <= 1.0):
        raise ScenarioError(path, f"{where}.{kind}", values, "a probability: must be { uniform = [lo, hi] } within [0, 1]")
    return kind, float(values[0]), float(values[1])


# --- derived scenarios -----------------------------------------------------------------------------------
def draw(vary: dict, rng: np.random.Generator) -> dict:
    """One value of each variation, in a fixed order (so that the draws do not depend on the file's order)."""
    values = {}
    for key in sorted(vary):
        kind, a, b = vary[key]
        values[key] = float(rng.uniform(a, b) if kind == "uniform" else rng.normal(a, b))
    return values


def scenario_name(run_id: str) -> str:
    """A run's scenario name: its id, or, when that is longer than a name may be (64 characters), its first 55
    and a digest of the whole (so that two long ids never share a name)."""
    if len(run_id) <= 64:
        return run_id
    return f"{run_id[:55]}-{hashlib.sha256(run_id.encode()).hexdigest()[:8]}"


def derive(base: dict, values: dict, rng: np.random.Generator, aircraft: str | None, name: str,
           energy_model: str | None = None, vary: dict | None = None) -> dict:
    """A copy of the base scenario document with the drawn variations applied, and, where ``vary`` (the sweep's
    distributions) varies the actual air, the ``[forecast]`` uncertainty those distributions give."""
    doc = {k: (dict(v) if isinstance(v, dict) else [dict(x) for x in v] if isinstance(v, list) else v)
           for k, v in base.items()}
    doc["scenario"] = dict(doc.get("scenario", {}), name=scenario_name(name))
    if aircraft:
        doc["scenario"]["aircraft"] = aircraft
    if energy_model:
        doc["planner"] = dict(doc.get("planner", {}), energy_model=energy_model)
    for t in doc.get("thermal", []):
        if "thermal_strength_scale" in values:
            key, default, _, _ = THERMAL_DEFAULTS[t.get("model", "allen")]
            t[key] = t.get(key, default) * values["thermal_strength_scale"]
        t["at"] = _jitter(t["at"], values.get("thermal_jitter_m", 0.0), rng)
    for p in doc.get("interest_point", []):
        p["at"] = _jitter(p["at"], values.get("interest_point_jitter_m", 0.0), rng)
    if "wind_speed_mps" in values or "wind_from_deg" in values:
        env = dict(doc.get("environment", {}))
        wind = dict(env.get("wind", {"from_deg": 0.0, "speed_mps": 0.0}))
        wind["speed_mps"] = max(values.get("wind_speed_mps", wind["speed_mps"]), 0.0)
        wind["from_deg"] = values.get("wind_from_deg", wind["from_deg"]) % 360.0
        env["wind"] = wind
        doc["environment"] = env
    for g in doc.get("glider", []):
        offset = values.get("start_height_offset_m", 0.0)
        if "altitude_m" in g:
            g["altitude_m"] = g["altitude_m"] + offset
    _actual_air(doc, values, rng)
    _forecast_uncertainty(doc, vary or {})
    return doc


def _forecast_uncertainty(doc: dict, vary: dict) -> None:
    """What the sweep's error distributions say of the forecast, as ``[forecast]`` keys (each one only where the
    base scenario's own ``[forecast]`` does not give it): a thermal exists with probability one minus the mean
    missing probability; its centre is off by the root-mean-square of the position error (e/sqrt(3) for a
    uniform [0, e]); its strength varies by the factor's standard deviation over its mean."""
    def moments(kind: str, a: float, b: float) -> tuple[float, float]:
        return ((a + b) / 2, (b - a) / math.sqrt(12)) if kind == "uniform" else (a, b)

    drawn = {}
    if "thermal_missing_probability" in vary:
        drawn["exists_probability"] = 1.0 - moments(*vary["thermal_missing_probability"])[0]
    if "thermal_position_error_m" in vary:
        drawn["position_sigma_m"] = math.hypot(*moments(*vary["thermal_position_error_m"]))
    if "thermal_strength_error" in vary:
        mean, sd = moments(*vary["thermal_strength_error"])
        drawn["strength_sigma"] = sd / max(mean, 0.05)         # the factor is held to at least 0.05
    if drawn:
        doc["forecast"] = drawn | dict(doc.get("forecast", {}))


def _actual_air(doc: dict, values: dict, rng: np.random.Generator) -> None:
    """Draw the air the flight meets from the forecast: every thermal moved by the position error in a random
    direction, its strength scaled by the strength error, gone with the missing probability; the wind's speed
    and direction off by their errors. Written as ``actual`` tables, so the derived scenario records it."""
    if not ACTUAL_AIR_KEYS & set(values):
        return
    for t in doc.get("thermal", []):
        if rng.uniform() < values.get("thermal_missing_probability", 0.0):
            t["actual"] = {"exists": False}
            continue
        angle, distance = rng.uniform(0.0, 2 * math.pi), values.get("thermal_position_error_m", 0.0)
        key, default, _, _ = THERMAL_DEFAULTS[t.get("model", "allen")]
        t["actual"] = {"offset_m": [distance * math.cos(angle), distance * math.sin(angle)],
                       key: t.get(key, default) * max(values.get("thermal_strength_error", 1.0), 0.05)}
    env = dict(doc.get("environment", {}))
    wind = dict(env.get("wind", {"from_deg": 0.0, "speed_mps": 0.0}))
    env["actual"] = {"wind": {"speed_mps": max(wind["speed_mps"] + values.get("wind_error_mps", 0.0), 0.0),
                              "from_deg": (wind["from_deg"] + values.get("wind_direction_error_deg", 0.0)) % 360.0}}
    doc["environment"] = env


def _jitter(at: list, distance: float, rng: np.random.Generator) -> list:
    angle = rng.uniform(0.0, 2 * math.pi)
    return [at[0] + distance * math.cos(angle), at[1] + distance * math.sin(angle)]


def tasks(sweep: dict, out: Path, record: str) -> list[Task]:
    """Every run of the sweep, with its derived scenario written to its folder and its key."""
    import tomli_w

    out_tasks = []
    for base_path, stem in zip(sweep["scenarios"], sweep["labels"]):
        base = resolve_names(tomllib.loads(base_path.read_text(encoding="utf-8")), base_path)
        for aircraft in sweep["aircraft"]:
            plane = aircraft or base.get("scenario", {}).get("aircraft", "coopsoar-uav")
            for model, (replan, share) in ((m, f) for m in sweep["energy_model"] for f in sweep["modes"]):
                for sample in range(sweep["samples"]):
                    rng = np.random.default_rng([sweep["seed"], sample])
                    values = draw(sweep["vary"], rng)
                    label = (f"-{model}" if model else "") + _mode_label(replan, share, sweep["modes"])
                    run_id = f"{sweep['name']}-{stem}-{plane}{label}-s{sample:03d}-seed{sweep['seed']}"
                    folder = out / run_id
                    folder.mkdir(parents=True, exist_ok=True)
                    path = folder / "scenario.toml"
                    text = tomli_w.dumps(derive(base, values, rng, aircraft, run_id, model, sweep["vary"]))
                    path.write_text(text, encoding="utf-8")
                    seed = int(np.random.SeedSequence([sweep["seed"], sample]).generate_state(1)[0])
                    key = run_key(text, plane, seed, replan, share)
                    out_tasks.append(Task(run_id, str(path), values, record, str(folder), seed, replan, share, key))
    return out_tasks


def run_key(scenario_text: str, aircraft: str, seed: int, replan: bool, share_thermals: bool) -> str:
    """A digest of everything a run's rows depend on: the derived scenario (its variations, energy model and
    aircraft name), the aircraft's files, the sensors' seed, the way of flying and BATCH_FORMAT. (The recording
    options are not in it: they change the files a run writes, not its rows.)"""
    parts = [BATCH_FORMAT, scenario_text, _aircraft_digest(aircraft), seed, replan, share_thermals]
    return hashlib.sha256(json.dumps(parts).encode()).hexdigest()[:20]


@functools.cache
def _aircraft_digest(name: str) -> str:
    """The aircraft's model, parameters and polar and the shared autopilot systems, as one digest: a re-measured
    polar or a retuned autopilot changes every run flown with them."""
    root = aircraft_dir(name)
    digest = hashlib.sha256()
    for path in sorted([*(root / name).glob("*.xml"), *(root / name).glob("*.toml"), *(root / "systems").glob("*.xml")]):
        digest.update(f"{path.relative_to(root)}\0".encode() + path.read_bytes())
    return digest.hexdigest()


# --- one run (the task every executor runs) --------------------------------------------------------------
def run_task(task: Task) -> list[dict]:
    """Plan and fly one derived scenario; its summary rows (one per glider), or one row saying why there is no
    flight: ``infeasible`` (a result: no plan reaches the goals) or ``error``."""
    started = time.perf_counter()
    base = {"run_id": task.run_id, "run_key": task.key, "seed": task.seed, "replan": task.replan,
            "share_thermals": task.share_thermals, **{f"vary_{k}": v for k, v in task.variation.items()}}
    try:
        summary = _fly(task)
    except InfeasibleScenario as exc:
        _clear_earlier_flight(Path(task.folder))
        return [{**base, "glider": "", "outcome": "infeasible", "error": "",
                 "wall_time_s": time.perf_counter() - started, "detail": " ".join(str(exc).split())}]
    except Exception as exc:                          # a failed run is a row, never the end of the batch
        message = f"{type(exc).__name__}: {exc}".splitlines()[0]
        return [{**base, "glider": "", "outcome": "error", "error": message,
                 "wall_time_s": time.perf_counter() - started, "detail": traceback.format_exc(limit=3)[-400:]}]
    rows = []
    for g in summary.gliders:
        rows.append({**base, "glider": g.id, "outcome": g.outcome, "error": "",
                     "predicted_loss_thesis_m": g.predicted_height_loss_m,
                     "predicted_loss_turn_aware_m": g.predicted_height_loss_turn_aware_m,
                     "flown_loss_m": g.flown_height_loss_m,
                     "cruise_error_thesis_pct": percent_error(g.predicted_cruise_loss_thesis_m,
                                                              g.air_relative_cruise_loss_m),
                     "cruise_error_turn_aware_pct": percent_error(g.predicted_cruise_loss_turn_aware_m,
                                                                  g.air_relative_cruise_loss_m),
                     "arrival_height_m": g.final_height_m,
                     "energy_model": g.energy_model,
                     "predicted_arrival_height_m": g.predicted_arrival_height_m,
                     "interest_points_reached": len(g.interest_points_reached),
                     "interest_points_passed": len(g.interest_points_passed),
                     "replans": sum(r["glider"] == g.id for r in summary.replans),
                     "first_replan_feasible": g.first_replan_feasible,
                     "arrival_margin_m": g.final_height_m - summary.reserve_m,
                     "thermals_visited": len(g.thermals), "thermals_found": sum(t.found for t in g.thermals),
                     "search_time_s": sum(t.search_time_s for t in g.thermals),
                     "interest_points_planned": len(g.interest_points_reached) + len(g.interest_points_missed),
                     "cross_track_rms_m": g.cross_track_rms_m, "cross_track_max_m": g.cross_track_max_m,
                     "landing_field": g.landing_field or "", "goal_probability": g.goal_probability,
                     "separation_losses": g.separation_losses, "min_separation_m": g.min_separation_m,
                     "wall_time_s": g.wall_time_s, "detail": g.outcome_detail})
    return rows


def _clear_earlier_flight(folder: Path) -> None:
    """A run found infeasible flies nothing: the files of its earlier flight (its scenario since changed) go, so
    that the folder matches its row. The folder is the batch's own (``tasks`` made it): all but the derived
    scenario goes."""
    for path in folder.iterdir():
        if path.is_dir() and not path.is_symlink():
            shutil.rmtree(path)
        elif path.name != "scenario.toml":
            path.unlink()


def _fly(task: Task) -> RunSummary:
    from soar.mission import run_mission

    return run_mission(task.scenario_path, task.folder, task.seed, record=task.record, overwrite=True,
                       replan=task.replan, share_thermals=task.share_thermals).summary


# --- results ---------------------------------------------------------------------------------------------
def results_path(out: Path) -> Path:
    try:
        import pyarrow  # noqa: F401

        return out / "results.parquet"
    except ImportError:
        return out / "results.csv"


def read_results(path: Path) -> list[dict]:
    """The rows of a results file (none when it does not exist); ScenarioError naming the file when it is not
    one that ``soar batch`` wrote (truncated, foreign, not readable)."""
    if not path.exists():
        return []
    try:
        rows = _rows(path)
    except Exception as exc:                      # pyarrow's and csv's errors on a damaged file have no one base
        raise ScenarioError(path, "file", str(path), f"not a readable results file ({type(exc).__name__}: "
                            f"{' '.join(str(exc).split())[:160]}): give --overwrite to replace it") from None
    if not all(isinstance(r.get("run_id"), str) and isinstance(r.get("outcome"), str) for r in rows):
        raise ScenarioError(path, "file", str(path), "not a results file of soar batch (no run_id and outcome "
                            "columns): give --overwrite to replace it")
    return rows


def _rows(path: Path) -> list[dict]:
    if path.suffix == ".parquet":
        import pyarrow.parquet as pq

        return pq.read_table(path).to_pylist()
    import csv

    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


def write_results(rows: list[dict], path: Path) -> None:
    """Atomically replace the results file (a kill never leaves it half written)."""
    columns = list(dict.fromkeys(k for r in rows for k in r))
    table = [{k: r.get(k) for k in columns} for r in rows]
    tmp = path.with_suffix(path.suffix + ".tmp")
    if path.suffix == ".parquet":
        import pyarrow as pa
        import pyarrow.parquet as pq

        pq.write_table(pa.Table.from_pylist(table), tmp)
    else:
        import csv

        with open(tmp, "w", newline="", encoding="utf-8") as f:
            writer = csv.DictWriter(f, fieldnames=columns)
            writer.writeheader()
            writer.writerows(table)
    os.replace(tmp, path)


# --- executors -------------------------------------------------------------------------------------------
class _Pool:
    """The local process pool, with the one interface the batch loop needs (submit, as_completed, close)."""

    def __init__(self, workers: int):
        from concurrent.futures import ProcessPoolExecutor

        self.executor = ProcessPoolExecutor(max_workers=workers, initializer=_worker_start)

    def submit(self, task):
        return self.executor.submit(run_task, task)

    def as_completed(self, futures):
        from concurrent.futures import as_completed

        return as_completed(futures)

    def close(self, abort: bool = False):
        """Wait for the running tasks; ``abort`` (Ctrl-C, SIGTERM) ends the workers instead."""
        if abort:
            for process in list(getattr(self.executor, "_processes", {}).values()):
                process.kill()
        self.executor.shutdown(wait=not abort, cancel_futures=True)


def _worker_start() -> None:
    """A pool worker dies with the batch (Linux: PR_SET_PDEATHSIG, even when the batch is SIGKILLed) and leaves
    Ctrl-C and SIGTERM to it (the batch ends its workers itself)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    if sys.platform.startswith("linux"):
        import ctypes

        pr_set_pdeathsig = 1
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(pr_set_pdeathsig, signal.SIGKILL, 0, 0, 0)
        if os.getppid() == 1:                      # the batch died before the call: go too
            os._exit(1)


class _Dask:
    """A Dask distributed client: an existing cluster (address) or a LocalCluster started here."""

    def __init__(self, address: str | None = None, local_workers: int | None = None):
        from distributed import Client, LocalCluster

        self.cluster = None
        if address is None:
            self.cluster = LocalCluster(n_workers=local_workers, threads_per_worker=1, processes=True,
                                        dashboard_address=None)
            address = self.cluster
        self.client = Client(address)

    def submit(self, task):
        return self.client.submit(run_task, task, pure=False, key=f"run-{task.run_id}")

    def as_completed(self, futures):
        from distributed import as_completed

        return as_completed(futures)

    def close(self, abort: bool = False):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def run_batch(sweep_path: str | Path, out: str | Path, workers: int = 1, scheduler: str | None = None,
              dask_local: int | None = None, record: str = "mcap", progress: bool | None = None,
              overwrite: bool = False) -> Path:
    """Run (or complete) a sweep: fly the runs that have no row, whose row is an error, or whose key changed;
    returns the results file. ScenarioError when the folder holds another sweep's batch (unless ``overwrite``,
    which replaces it: every run is flown again), its results file is damaged, or another batch is writing it."""
    sweep = load_sweep(sweep_path)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    with locked(out, LOCK, "soar batch"):
        path = results_path(out)
        earlier = _earlier_batch(out, sweep["name"], path, overwrite)
        all_tasks = tasks(sweep, out, record)
        _write_manifest(out, sweep["name"], earlier["runs"] + [t.run_id for t in all_tasks])
        rows, todo = _what_to_fly(earlier["rows"], all_tasks)
        if rows != earlier["rows"]:                     # rows of changed runs, or of runs no longer in the sweep
            write_results(rows, path)
        rows = _fly_all(todo, rows, path, len(all_tasks), _executor(workers, scheduler, dask_local), progress)
        from soar.batch_report import write_batch_report

        write_batch_report(rows, out, sweep["name"])
    return path


def _executor(workers: int, scheduler: str | None, dask_local: int | None):
    return _Dask(scheduler, dask_local) if scheduler or dask_local is not None else _Pool(workers)


def _fly_all(todo: list[Task], rows: list[dict], path: Path, total: int, executor, progress: bool | None) -> list[dict]:
    """Fly the tasks, adding each run's rows to ``rows`` and rewriting the results file as each finishes."""
    report = _Progress(total, progress)
    aborted = True
    try:
        futures = [executor.submit(t) for t in todo]
        for future in executor.as_completed(futures):
            rows = sorted(rows + future.result(), key=lambda r: (r["run_id"], r["glider"]))
            write_results(rows, path)
            report.step(rows)
        aborted = False
    finally:
        executor.close(abort=aborted)
        report.close()
    return rows


def _what_to_fly(rows: list[dict], all_tasks: list[Task]) -> tuple[list[dict], list[Task]]:
    """The earlier rows to keep and the tasks to fly, saying (one line each) how many runs are kept, changed,
    failed last time, not flown yet, and no longer in the sweep."""
    earlier: dict[str, list[dict]] = {}
    for r in rows:
        earlier.setdefault(r["run_id"], []).append(r)
    groups: dict[str, list[Task]] = {"kept": [], "changed": [], "failed": [], "new": []}
    for t in all_tasks:
        old = earlier.get(t.run_id)
        group = ("new" if old is None else "changed" if any(r.get("run_key") != t.key for r in old)
                 else "failed" if any(r["outcome"] in RETRIED_OUTCOMES for r in old) else "kept")
        groups[group].append(t)
    dropped = len(set(earlier) - {t.run_id for t in all_tasks})
    said = {"kept": "already flown: kept", "changed": "changed since the last batch: re-flying {them}",
            "failed": "failed last time: flying {them} again", "new": "not flown yet"}
    for group, what in said.items():
        if groups[group]:
            _say(len(groups[group]), what)
    if dropped:
        _say(dropped, "no longer in the sweep: {their} rows are dropped (the folders are kept)")
    todo = groups["changed"] + groups["failed"] + groups["new"]
    if not todo:
        print("batch: nothing to fly", flush=True)
    kept = [r for t in groups["kept"] for r in earlier[t.run_id]]
    return sorted(kept, key=lambda r: (r["run_id"], r["glider"])), sorted(todo, key=lambda t: t.run_id)


def _say(count: int, what: str) -> None:
    one = count == 1
    words = {"them": "it" if one else "them", "their": "its" if one else "their"}
    print(f"batch: {count} run{'' if one else 's'} {what.format(**words)}", flush=True)


# --- the output folder -----------------------------------------------------------------------------------


def _earlier_batch(out: Path, name: str, path: Path, overwrite: bool) -> dict:
    """The rows and run folders of the batch already in ``out``: refused when it is another sweep's (a results
    file without a manifest counts as another's), unless ``overwrite``, which removes that batch."""
    if overwrite:
        _remove_batch(out)
        return {"rows": [], "runs": []}
    manifest = _read_manifest(out)
    if manifest is None and path.exists():
        raise ScenarioError(out, "output", str(out), f"holds {path.name} of a batch without {MANIFEST} (another "
                            "sweep, or an older soar): give --overwrite to replace it, or another -o folder")
    if manifest is not None and manifest["sweep"] != name:
        raise ScenarioError(out, "output", str(out), f"holds the batch of sweep {manifest['sweep']!r}, not "
                            f"{name!r}: give --overwrite to replace it, or another -o folder")
    return {"rows": read_results(path), "runs": manifest["runs"] if manifest else []}


def _read_manifest(out: Path) -> dict | None:
    path = out / MANIFEST
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None
    except (OSError, ValueError) as exc:
        raise ScenarioError(path, "file", str(path), f"not readable ({exc}): give --overwrite to replace the "
                            "batch") from None
    if not (isinstance(manifest, dict) and isinstance(manifest.get("sweep"), str)
            and isinstance(manifest.get("runs"), list) and all(isinstance(r, str) for r in manifest["runs"])):
        raise ScenarioError(path, "file", str(path), "not a batch manifest: give --overwrite to replace the batch")
    return manifest


def _write_manifest(out: Path, name: str, runs: list[str]) -> None:
    """The folder's sweep and every run folder its batches made (``--overwrite`` removes exactly those)."""
    manifest = {"format_version": BATCH_FORMAT, "sweep": name, "runs": sorted(set(runs))}
    tmp = out / f".partial-{MANIFEST}"
    tmp.write_text(json.dumps(manifest, indent=1) + "\n", encoding="utf-8")
    os.replace(tmp, out / MANIFEST)


def _remove_batch(out: Path) -> None:
    """Remove what a batch wrote: its run folders (those its manifest lists, when it can be read), results,
    report and manifest."""
    try:
        runs = (_read_manifest(out) or {"runs": []})["runs"]
    except ScenarioError:
        runs = []
    for run in runs:
        folder = out / run
        if NAME_PATTERN.fullmatch(run) and folder.is_dir() and not folder.is_symlink():
            shutil.rmtree(folder)
    for name in ("results.parquet", "results.csv", "batch-report.md", "batch-report.html", "batch-report.png",
                 MANIFEST):
        (out / name).unlink(missing_ok=True)


class _Progress:
    """A progress bar on a terminal; plain periodic lines elsewhere (CI)."""

    def __init__(self, total: int, bar: bool | None):
        self.total = total
        self.bar = sys.stdout.isatty() and not os.environ.get("CI") if bar is None else bar
        self.last = time.monotonic()
        if self.bar:
            from rich.progress import Progress

            self.progress = Progress(transient=False)
            self.progress.start()
            self.job = self.progress.add_task("runs", total=total)

    def step(self, rows: list[dict]) -> None:
        """Show the batch's state from all its rows (kept and new), counted as ``soar batch``'s last line counts."""
        runs = {r["run_id"] for r in rows}
        at_goal = len(runs - {r["run_id"] for r in rows if r["outcome"] != "goal"})
        if self.bar:
            self.progress.update(self.job, completed=len(runs))
        elif time.monotonic() - self.last > 10.0 or len(runs) == self.total:
            self.last = time.monotonic()
            print(f"batch: {len(runs)}/{self.total} runs finished, {at_goal} with every glider at its goal", flush=True)

    def close(self) -> None:
        if self.bar:
            self.progress.stop()
