"""Flight benchmark: the harness's steps per second (autopilot, thermal field, MCAP and Rerun recorders) against
bare JSBSim stepping the same aircraft, their ratio (the target was >= 0.5), and where a harness step's time
goes, measured in one run:

    python bench/flight.py [SCENARIO] [--navigation-hz HZ]      (default runs/thesis/s1.toml, the flight's own rate)

The mission is flown as ``soar fly`` flies it, through the scenario's actual air, but without the replanner: a
replan is planning, not the flight loop (``bench/replanning.py`` measures it).

A step is one JSBSim step (120 Hz); the harness flies a navigation tick of several steps at a time (12 at 10 Hz),
and JSBSim runs the guidance law and the inner loops inside its own step, so "fdm.run" in the parts table includes
them while bare JSBSim runs the same aircraft with them disengaged.

The harness's ceiling is measured too: JSBSim as the harness drives it, without the harness. The flight's own
writes into each airframe (the updraft, the path to follow, the steps) are captured and replayed into new airframes,
started as the pilots start them; the replay must end in the flight's final state, bit for bit. Its steps per second
over bare JSBSim's are the ratio the harness would reach if its navigation and recording cost nothing, and the
difference of the two per-step times is what navigation and recording cost, against what a ratio of 0.5 leaves them.

The per-part table comes from instrumented flights of the same mission: each part's methods are wrapped in a
timer for that flight only, and "rest" is that flight's wall time less the parts and less the wrappers' own cost
outside their timers (calibrated here), so the table adds up within one flight and a change of load on the shared
machine between flights does not end up in "rest". Bare JSBSim, the harness, the replay and an instrumented
flight are measured in turn, ROUNDS times, and the fastest of each kept: a burst of load from elsewhere on the
machine (its speed changes by tens of percent from one minute to the next) then flatters no side of the ratio,
and no part of the table (one instrumented flight at a loaded moment showed JSBSim's step at 17 us where quiet
flights show 9).
"""
from __future__ import annotations

import argparse
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import sim.flight  # noqa: E402
from planner import ThermalField  # noqa: E402
from sim.autopilot import Autopilot  # noqa: E402
from sim.flight import FlightConfig, Pilot, fly_plan, start_pilots  # noqa: E402
from sim.geodesy import LocalFrame  # noqa: E402
from sim.jsbsim_io import Airframe, InitialState  # noqa: E402
from sim.route import RouteTracker  # noqa: E402
from sim.sensors import Sensors  # noqa: E402
from sim.trim import trim_glider  # noqa: E402
from soar.cli import REFUSED, refused  # noqa: E402
from soar.mission import flyable_plan  # noqa: E402
from soar.record.mcap_log import McapRecorder  # noqa: E402
from soar.record.rerun_log import RerunRecorder  # noqa: E402

SCENARIO = ROOT / "runs" / "thesis" / "s1.toml"
BARE_STEPS = 60_000
ROUNDS = 3                  # bare JSBSim, the harness and the replay measured in turn; the fastest of each kept

#: the parts of a step: (label, [(class, method), ...]); "rest" is what the step spends outside them
PARTS = [
    ("fdm.run (JSBSim, with the guidance law and inner loops)", [(Airframe, "run")]),
    ("state read", [(Airframe, "state")]),
    ("thermal field", [(sim.flight, "point_updraft")]),          # the compiled function it returns is timed
    ("route projection", [(RouteTracker, "project")]),
    ("sensors", [(Sensors, "read")]),
    ("geodesy (latitude and longitude to the local frame)", [(LocalFrame, "to_local")]),
    ("path and updraft written into JSBSim", [(Airframe, "follow"), (Airframe, "set_updraft"), (Airframe, "set_air")]),
    ("thermalling (circling, EKF, its path)", [(Autopilot, "_thermal_guidance")]),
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


#: what the flight loop writes into an airframe once it is engaged: the physics depends on nothing else
FLIGHT_WRITES = ("set_air", "set_updraft", "follow", "run")


def captured_writes(scenario, plan, air, config: FlightConfig) -> tuple[list[list], list]:
    """Fly the mission without recorders and keep, per glider, every write the flight loop made into its airframe
    after ``engage`` (method name and arguments, in order), and each airframe's final state."""
    logs: dict[int, list] = {}
    airframes: list[Airframe] = []
    original = {name: Airframe.__dict__[name] for name in ("engage", *FLIGHT_WRITES)}

    def engage(self, *args):
        original["engage"](self, *args)
        logs[id(self)] = []
        airframes.append(self)

    def logged(name):
        def write(self, *args):
            original[name](self, *args)
            if id(self) in logs:
                logs[id(self)].append((name, args))
        return write

    with _patched([(Airframe, "engage", engage)] + [(Airframe, name, logged(name)) for name in FLIGHT_WRITES]):
        fly_plan(scenario, plan, air, config)
    return [logs[id(a)] for a in airframes], [a.state() for a in airframes]


def replay(pilots: list[Pilot], writes: list[list]) -> float:
    """Wall seconds of JSBSim as the harness drives it, without the harness: each pilot's airframe in turn given
    the flight's own writes (``captured_writes``) and nothing else (no navigation, no recording)."""
    started = time.perf_counter()
    for pilot, log in zip(pilots, writes):
        airframe = pilot.airframe
        for name, args in log:
            getattr(airframe, name)(*args)
    return time.perf_counter() - started


def replay_seconds(scenario, plan, air, config: FlightConfig, writes: list[list], final: list) -> float:
    """``replay`` of a captured flight; the physics must end where the flight ended, bit for bit, or the replay
    measured something else."""
    pilots = start_pilots(scenario, plan, air, config)
    seconds = replay(pilots, writes)
    if [p.airframe.state() for p in pilots] != final:
        raise RuntimeError("the replayed physics did not end where the flight did")
    return seconds


@contextmanager
def _patched(replacements: list[tuple]):
    """Each (owner, name, value) set for the duration of the block, and the originals put back however it ends."""
    saved = [(owner, name, owner.__dict__[name]) for owner, name, _ in replacements]
    for owner, name, value in replacements:
        setattr(owner, name, value)
    try:
        yield
    finally:
        for owner, name, value in saved:
            setattr(owner, name, value)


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
    """(seconds, calls) per part over one flight with every part's methods wrapped in a timer, and that flight's
    wall seconds. A part called inside another is counted in both (thermalling's exit event, which the recorders
    log: a few calls per flight)."""
    seconds = {label: 0.0 for label, _ in PARTS}
    calls = {label: 0 for label, _ in PARTS}
    replacements = []
    for label, methods in PARTS:
        for owner, name in methods:
            method = owner.__dict__[name]
            if owner is sim.flight:                 # the field: time the function point_updraft compiles
                replacements.append((owner, name, lambda field, m=method, k=label: _timed(k, m(field), seconds, calls)))
            else:
                replacements.append((owner, name, _timed(label, method, seconds, calls)))
    with _patched(replacements):
        wall, _ = fly_recorded(scenario_path, scenario, plan, air, folder, config)
    return seconds, calls, wall


def arguments() -> argparse.Namespace:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", type=Path, default=SCENARIO)
    parser.add_argument("--navigation-hz", type=float, default=FlightConfig.navigation_hz)
    return parser.parse_args()


def main() -> int:
    """The scenario read, checked and planned as `soar fly` does, with its one-line errors and exit codes for a
    bad file (2) or a mission that cannot be flown (3); then the measurement."""
    args = arguments()
    try:
        scenario, plan = flyable_plan(args.scenario)
    except REFUSED as exc:
        return refused(exc)
    measure(args.scenario, scenario, plan, FlightConfig(navigation_hz=args.navigation_hz))
    return 0


def measure(scenario_path: Path, scenario, plan, config: FlightConfig) -> None:
    """Fly the plan in turn bare, as the harness, replayed and instrumented, ROUNDS times, and print the tables."""
    air = ThermalField.actual(scenario)                 # the air `soar fly` flies through
    writes, final = captured_writes(scenario, plan, air, config)
    bares, walls, replays, parts = [], [], [], []
    with tempfile.TemporaryDirectory() as folder:
        for _ in range(ROUNDS):
            bares.append(bare_rate(scenario.aircraft))
            wall, steps = fly_recorded(scenario_path, scenario, plan, air, Path(folder), config)
            walls.append(wall)
            replays.append(replay_seconds(scenario, plan, air, config, writes, final))
            parts.append(instrumented(scenario_path, scenario, plan, air, Path(folder), config))
    seconds, calls, timed_wall = min(parts, key=lambda part: part[2])      # the quietest instrumented flight
    bare, harness, replayed = max(bares), steps / min(walls), steps / min(replays)
    overhead = _timer_cost()
    print(f"{scenario_path.name}, {scenario.aircraft}, {len(plan.routes.gliders)} gliders, {steps} steps at "
          f"{1 / config.dt:.0f} Hz, navigation {config.navigation_hz:.0f} Hz, logging {config.log_hz:.0f} Hz, "
          f"MCAP + Rerun recording\n")
    print("| | steps/s | us per step |")
    print("|---|---|---|")
    print(f"| bare JSBSim (fdm.run only) | {bare:.0f} | {1e6 / bare:.1f} |")
    print(f"| harness (autopilot, field, both recorders) | {harness:.0f} | {1e6 / harness:.1f} |")
    print(f"| JSBSim as the harness drives it (the flight's own writes replayed: no navigation, no recording) | "
          f"{replayed:.0f} | {1e6 / replayed:.1f} |")
    print(f"\nratio harness / bare: {harness / bare:.2f} (target >= 0.5); its ceiling, replay / bare: {replayed / bare:.2f}")
    print(f"navigation and recording per step: {1e6 / harness - 1e6 / replayed:.1f} us; a ratio of 0.5 leaves them "
          f"{2e6 / bare - 1e6 / replayed:.1f} us\n")
    print("| part | calls per step | us per call | us per step |")
    print("|---|---|---|---|")
    for label, _ in PARTS:
        per_call = 1e6 * seconds[label] / calls[label] if calls[label] else 0.0
        print(f"| {label} | {calls[label] / steps:.3f} | {per_call:.2f} | {1e6 * seconds[label] / steps:.2f} |")
    step = timed_wall - sum(calls.values()) * overhead
    rest = step - sum(seconds.values())
    print(f"| rest (the route's path geometry, modes, records, interest points, bookkeeping) | | | {1e6 * rest / steps:.2f} |")
    print(f"| whole step of the instrumented flight, wrappers' cost taken off | | | {1e6 * step / steps:.2f} |")


if __name__ == "__main__":
    sys.exit(main())
