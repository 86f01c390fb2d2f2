"""Flight benchmark: the harness's steps per second (autopilot, thermal field, MCAP and Rerun recorders) against
bare JSBSim stepping the same aircraft, their ratio (issue 17's target: >= 0.5), and where a harness step's time
goes, measured in one run:

    python bench/flight.py [SCENARIO] [--navigation-hz HZ]      (default runs/thesis/s1.toml, the flight's own rate)

A step is one JSBSim step (120 Hz); the harness flies a navigation tick of several steps at a time (12 at 10 Hz),
and JSBSim runs the guidance law and the inner loops inside its own step, so "fdm.run" in the parts table includes
them while bare JSBSim runs the same aircraft with them disengaged.

The per-part table comes from a second, instrumented flight of the same mission: each part's methods are wrapped
in a timer for that flight only, and "rest" is that flight's wall time less the parts and less the wrappers' own
cost outside their timers (calibrated here), so the table adds up within one flight and a change of load on the
shared machine between the two flights does not end up in "rest". Bare JSBSim is measured before and after the
harness, and the harness flown twice, and the faster of each kept: a burst of load from elsewhere on the machine
(its speed changes by tens of percent from one minute to the next) then flatters neither side of the ratio.
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import planner  # noqa: E402
import sim.flight  # noqa: E402
from planner.air import ThermalField  # noqa: E402
from planner.scenario import load_scenario  # noqa: E402
from sim.flight import FlightConfig, fly_plan  # noqa: E402
from sim.jsbsim_io import Airframe, InitialState  # noqa: E402
from sim.route import RouteTracker  # noqa: E402
from sim.sensors import Sensors  # noqa: E402
from sim.trim import trim_glider  # noqa: E402
from soar.record.mcap_log import McapRecorder  # noqa: E402
from soar.record.rerun_log import RerunRecorder  # noqa: E402

SCENARIO = ROOT / "runs" / "thesis" / "s1.toml"
BARE_STEPS = 60_000

#: the parts of a step: (label, [(class, method), ...]); "rest" is what the step spends outside them
PARTS = [
    ("fdm.run (JSBSim, with the guidance law and inner loops)", [(Airframe, "run")]),
    ("state read", [(Airframe, "state")]),
    ("thermal field", [(sim.flight, "point_updraft")]),          # the compiled function it returns is timed
    ("route projection", [(RouteTracker, "project")]),
    ("sensors", [(Sensors, "read")]),
    ("recorders (MCAP + Rerun)", [(McapRecorder, "record"), (McapRecorder, "event"), (McapRecorder, "close"),
                                  (RerunRecorder, "record"), (RerunRecorder, "event"), (RerunRecorder, "close")]),
]


def bare_rate(aircraft: str, steps: int = BARE_STEPS) -> float:
    """Steps per second of ``fdm.run()`` alone, trimmed in still air."""
    airframe = Airframe(aircraft)
    trim_glider(airframe, InitialState(2000.0, 12.0, 90.0))
    run = airframe.fdm.run
    started = time.perf_counter()
    for _ in range(steps):
        run()
    return steps / (time.perf_counter() - started)


def fly_recorded(scenario_path: Path, scenario, plan, air, folder: Path, config: FlightConfig) -> tuple[float, int]:
    """Wall seconds of one whole mission with both recorders (their set-up excluded, their closing included), and
    the JSBSim steps it flew."""
    recorders = (McapRecorder(folder / "b.mcap", scenario, plan, 0, scenario_path, air),
                 RerunRecorder(folder / "b.rrd", scenario, plan, 0, air))
    started = time.perf_counter()
    flights = fly_plan(scenario, plan, air, config, recorders=recorders)           # closes the recorders
    return time.perf_counter() - started, sum(f.steps for f in flights)


def _timed(label: str, method, seconds: dict, calls: dict):
    """``method`` with its time and calls added to ``seconds[label]`` and ``calls[label]``."""
    def timed(*args, **kwargs):
        started = time.perf_counter()
        try:
            return method(*args, **kwargs)
        finally:
            seconds[label] += time.perf_counter() - started
            calls[label] += 1
    return timed


def _timer_cost() -> float:
    """Seconds a timing wrapper adds to one call outside the interval it measures (a wrapped no-op's call less
    what its timer measured)."""
    seconds, calls, n = {"noop": 0.0}, {"noop": 0}, 200_000
    noop = _timed("noop", lambda: None, seconds, calls)
    started = time.perf_counter()
    for _ in range(n):
        noop()
    return (time.perf_counter() - started - seconds["noop"]) / n


def instrumented(scenario_path: Path, scenario, plan, air, folder: Path, config: FlightConfig) -> tuple[dict, dict, float]:
    """(seconds, calls) per part over a second flight with every part's methods wrapped in a timer, and that
    flight's wall seconds."""
    seconds = {label: 0.0 for label, _ in PARTS}
    calls = {label: 0 for label, _ in PARTS}
    saved = []
    for label, methods in PARTS:
        for owner, name in methods:
            method = owner.__dict__[name]
            saved.append((owner, name, method))
            if owner is sim.flight:                 # the field: time the function point_updraft compiles
                setattr(owner, name, lambda field, m=method, k=label: _timed(k, m(field), seconds, calls))
            else:
                setattr(owner, name, _timed(label, method, seconds, calls))
    try:
        wall, _ = fly_recorded(scenario_path, scenario, plan, air, folder, config)
    finally:
        for owner, name, method in saved:
            setattr(owner, name, method)
    return seconds, calls, wall


def arguments() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", type=Path, default=SCENARIO)
    parser.add_argument("--navigation-hz", type=float, default=FlightConfig.navigation_hz)
    return parser.parse_args()


def main() -> None:
    args = arguments()
    scenario_path = args.scenario
    scenario = load_scenario(scenario_path)
    plan = planner.plan(scenario)
    air = ThermalField.of(scenario)
    config = FlightConfig(navigation_hz=args.navigation_hz)
    with tempfile.TemporaryDirectory() as folder:
        bare = bare_rate(scenario.aircraft)
        wall, steps = fly_recorded(scenario_path, scenario, plan, air, Path(folder), config)
        bare = max(bare, bare_rate(scenario.aircraft))
        wall = min(wall, fly_recorded(scenario_path, scenario, plan, air, Path(folder), config)[0])
        seconds, calls, timed_wall = instrumented(scenario_path, scenario, plan, air, Path(folder), config)
    harness = steps / wall
    overhead = _timer_cost()
    print(f"{scenario_path.name}, {scenario.aircraft}, {len(plan.routes.gliders)} gliders, {steps} steps at "
          f"{1 / config.dt:.0f} Hz, navigation {config.navigation_hz:.0f} Hz, logging {config.log_hz:.0f} Hz, "
          f"MCAP + Rerun recording\n")
    print("| | steps/s | us per step |")
    print("|---|---|---|")
    print(f"| bare JSBSim (fdm.run only) | {bare:.0f} | {1e6 / bare:.1f} |")
    print(f"| harness (autopilot, field, both recorders) | {harness:.0f} | {1e6 / harness:.1f} |")
    print(f"\nratio harness / bare: {harness / bare:.2f} (target >= 0.5)\n")
    print("| part | calls per step | us per call | us per step |")
    print("|---|---|---|---|")
    for label, _ in PARTS:
        per_call = 1e6 * seconds[label] / calls[label] if calls[label] else 0.0
        print(f"| {label} | {calls[label] / steps:.3f} | {per_call:.2f} | {1e6 * seconds[label] / steps:.2f} |")
    step = timed_wall - sum(calls.values()) * overhead
    rest = step - sum(seconds.values())
    print(f"| rest (geodesy, path geometry and its writes, modes, bookkeeping) | | | {1e6 * rest / steps:.2f} |")
    print(f"| whole step of the instrumented flight, wrappers' cost taken off | | | {1e6 * step / steps:.2f} |")


if __name__ == "__main__":
    main()
