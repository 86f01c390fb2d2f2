"""Flight benchmark: the harness's steps per second (autopilot, thermal field, MCAP and Rerun recorders) against
bare JSBSim stepping the same aircraft, their ratio (issue 17's target: >= 0.5), and where a harness step's time
goes, measured in one run:

    python bench/flight.py [SCENARIO]        (default runs/thesis/s1.toml)

The per-part table comes from a second, instrumented flight of the same mission: each part's methods are wrapped
in a timer for that flight only (the timer's own cost, calibrated here, is taken off each call), and "rest" is the
uninstrumented step less the parts. Bare JSBSim is measured before and after the harness and the faster kept, so
that a burst of load from elsewhere on the machine does not flatter the ratio.
"""
from __future__ import annotations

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
from sim.control import InnerLoops  # noqa: E402
from sim.flight import FlightConfig, fly_plan  # noqa: E402
from sim.jsbsim_io import Airframe, InitialState  # noqa: E402
from sim.route import RouteTracker  # noqa: E402
from sim.trim import trim_glider  # noqa: E402
from soar.record.mcap_log import McapRecorder  # noqa: E402
from soar.record.rerun_log import RerunRecorder  # noqa: E402

SCENARIO = ROOT / "runs" / "thesis" / "s1.toml"
BARE_STEPS = 60_000

#: the parts of a step: (label, [(class, method), ...]); "rest" is what the step spends outside them
PARTS = [
    ("fdm.run (JSBSim)", [(Airframe, "run")]),
    ("thermal field", [(sim.flight, "point_updraft")]),          # the compiled function it returns is timed
    ("route projection", [(RouteTracker, "project")]),
    ("inner loops", [(InnerLoops, "step")]),
    ("recorders (MCAP + Rerun)", [(McapRecorder, "record"), (McapRecorder, "event"), (McapRecorder, "close"),
                                  (RerunRecorder, "record"), (RerunRecorder, "event"), (RerunRecorder, "close")]),
]


def bare_rate(aircraft: str, steps: int = BARE_STEPS) -> float:
    """Steps per second of ``fdm.run()`` alone, trimmed in still air."""
    airframe = Airframe(aircraft)
    trim_glider(airframe, InitialState(2000.0, 12.0, 90.0))
    started = time.perf_counter()
    for _ in range(steps):
        airframe.run()
    return steps / (time.perf_counter() - started)


def fly_recorded(scenario_path: Path, scenario, plan, air, folder: Path) -> float:
    """Wall seconds of one whole mission with both recorders (their set-up excluded, their closing included)."""
    recorders = (McapRecorder(folder / "b.mcap", scenario, plan, 0, scenario_path, air),
                 RerunRecorder(folder / "b.rrd", scenario, plan, 0, air))
    started = time.perf_counter()
    fly_plan(scenario, plan, air, recorders=recorders)           # closes the recorders
    return time.perf_counter() - started


def _timer_cost() -> float:
    """Seconds a timing wrapper adds to one call (subtracted from every wrapped call)."""
    totals = [0.0]

    def timed():
        started = time.perf_counter()
        totals[0] += time.perf_counter() - started

    n = 200_000
    started = time.perf_counter()
    for _ in range(n):
        timed()
    return (time.perf_counter() - started) / n - totals[0] / n


def instrumented(scenario_path: Path, scenario, plan, air, folder: Path) -> tuple[dict, dict]:
    """(seconds, calls) per part over a second flight with every part's methods wrapped in a timer."""
    seconds = {label: 0.0 for label, _ in PARTS}
    calls = {label: 0 for label, _ in PARTS}
    saved = []

    def wrap(label, method):
        def timed(*args, **kwargs):
            started = time.perf_counter()
            try:
                return method(*args, **kwargs)
            finally:
                seconds[label] += time.perf_counter() - started
                calls[label] += 1
        return timed

    def wrap_compiled(label, compile_):
        return lambda field: wrap(label, compile_(field))

    for label, methods in PARTS:
        for owner, name in methods:
            saved.append((owner, name, owner.__dict__[name]))
            timed = wrap_compiled if owner is sim.flight else wrap
            setattr(owner, name, timed(label, owner.__dict__[name]))
    try:
        fly_recorded(scenario_path, scenario, plan, air, folder)
    finally:
        for owner, name, method in saved:
            setattr(owner, name, method)
    return seconds, calls


def main() -> None:
    scenario_path = Path(sys.argv[1]) if len(sys.argv) > 1 else SCENARIO
    scenario = load_scenario(scenario_path)
    plan = planner.plan(scenario)
    air = ThermalField.of(scenario)
    config = FlightConfig()
    with tempfile.TemporaryDirectory() as folder:
        bare = bare_rate(scenario.aircraft)
        wall = fly_recorded(scenario_path, scenario, plan, air, Path(folder))
        bare = max(bare, bare_rate(scenario.aircraft))
        seconds, calls = instrumented(scenario_path, scenario, plan, air, Path(folder))
    steps = calls[PARTS[0][0]]
    harness = steps / wall
    overhead = _timer_cost()
    print(f"{scenario_path.name}, {scenario.aircraft}, {len(plan.routes.gliders)} gliders, {steps} steps at "
          f"{1 / config.dt:.0f} Hz, guidance {config.guidance_hz:.0f} Hz, logging {config.log_hz:.0f} Hz, "
          f"MCAP + Rerun recording\n")
    print("| | steps/s | us per step |")
    print("|---|---|---|")
    print(f"| bare JSBSim (fdm.run only) | {bare:.0f} | {1e6 / bare:.1f} |")
    print(f"| harness (autopilot, field, both recorders) | {harness:.0f} | {1e6 / harness:.1f} |")
    print(f"\nratio harness / bare: {harness / bare:.2f} (target >= 0.5)\n")
    print("| part | calls per step | us per call | us per step |")
    print("|---|---|---|---|")
    parts_total = 0.0
    for label, _ in PARTS:
        net = max(seconds[label] - calls[label] * overhead, 0.0)
        parts_total += net
        per_call = 1e6 * net / calls[label] if calls[label] else 0.0
        print(f"| {label} | {calls[label] / steps:.3f} | {per_call:.2f} | {1e6 * net / steps:.2f} |")
    rest = wall - parts_total
    print(f"| rest (state, geodesy, guidance law, modes, bookkeeping) | 1 | | {1e6 * rest / steps:.2f} |")
    print(f"| whole harness step | | | {1e6 * wall / steps:.2f} |")


if __name__ == "__main__":
    main()
