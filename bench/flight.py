"""Flight benchmark: simulated seconds per wall-clock second of one glider flown by the harness (autopilot,
thermal field, recording) against bare JSBSim stepping the same aircraft, measured in one run.

    python bench/flight.py
"""
from __future__ import annotations

import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

import planner  # noqa: E402
from planner.air import ThermalField  # noqa: E402
from planner.plans import Plan  # noqa: E402
from planner.routes import RoutePlan  # noqa: E402
from planner.scenario import load_scenario  # noqa: E402
from sim.flight import fly_plan  # noqa: E402
from sim.jsbsim_io import Airframe, InitialState  # noqa: E402
from sim.trim import trim_glider  # noqa: E402

SCENARIO = ROOT / "runs" / "thesis" / "s1.toml"


def bare_rate(aircraft: str, steps: int) -> float:
    airframe = Airframe(aircraft)
    trim_glider(airframe, InitialState(2000.0, 12.0, 90.0))
    started = time.perf_counter()
    for _ in range(steps):
        airframe.run()
    return steps * airframe.dt / (time.perf_counter() - started)


def recorder_overhead(scenario, plan: Plan, air, folder: Path) -> list[tuple]:
    """Wall time of the whole mission with no recorder, MCAP only, Rerun only and both, in one run."""
    from soar.record.mcap_log import McapRecorder
    from soar.record.rerun_log import RerunRecorder

    rows = []
    for name in ("off", "mcap", "rerun", "both"):
        recorders = []
        if name in ("mcap", "both"):
            recorders.append(McapRecorder(folder / "b.mcap", scenario, plan, 0, SCENARIO, air))
        if name in ("rerun", "both"):
            recorders.append(RerunRecorder(folder / "b.rrd", scenario, plan, 0, air))
        started = time.perf_counter()
        flights = fly_plan(scenario, plan, air, recorders=tuple(recorders))     # closes the recorders
        wall = time.perf_counter() - started
        sim_min = sum(float(f.records["t"][-1]) for f in flights) / 60.0
        per_minute = [r.path.stat().st_size / sim_min / 1e6 for r in recorders]
        mcap_mb = per_minute[0] if name in ("mcap", "both") else None
        rrd_mb = per_minute[-1] if name in ("rerun", "both") else None
        rows.append((name, wall, mcap_mb, rrd_mb))
    return rows


def main() -> None:
    scenario = load_scenario(SCENARIO)
    plan = planner.plan(scenario)
    air = ThermalField.of(scenario)
    rows = []
    for route in plan.routes.gliders:
        one = Plan(plan.scenario, plan.solver, plan.visits, RoutePlan((route,), plan.routes.kappa_max, 0.0))
        (flight,) = fly_plan(scenario, one, air)
        sim_s = float(flight.records["t"][-1])
        rows.append((route.id, sim_s, flight.wall_time_s, bare_rate(scenario.aircraft, int(sim_s * 120))))
    print(f"{SCENARIO.name}, {scenario.aircraft}, 120 Hz, guidance 60 Hz, logging 10 Hz, one run\n")
    print("| glider | sim s | harness wall s | harness x real time | bare JSBSim x real time | overhead |")
    print("|---|---|---|---|---|---|")
    for gid, sim_s, wall, bare in rows:
        print(f"| {gid} | {sim_s:.0f} | {wall:.2f} | {sim_s / wall:.0f} | {bare:.0f} | {bare / (sim_s / wall):.1f}x |")
    import tempfile

    with tempfile.TemporaryDirectory() as folder:
        rows = recorder_overhead(scenario, plan, air, Path(folder))
    base = rows[0][1]
    print("\nrecorders, whole mission (2 gliders), logging at 10 Hz\n")
    print("| recorders | wall s | overhead | MCAP MB per glider-minute | RRD MB per glider-minute |")
    print("|---|---|---|---|---|")
    for name, wall, mcap_mb, rrd_mb in rows:
        fmt = lambda v: "-" if v is None else f"{v:.2f}"  # noqa: E731
        print(f"| {name} | {wall:.2f} | {100 * (wall / base - 1):+.0f} % | {fmt(mcap_mb)} | {fmt(rrd_mb)} |")


if __name__ == "__main__":
    main()
