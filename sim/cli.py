"""The ``soar`` command line.

Exit status: 0 success, 2 bad input (one line naming file, field and value), 3 no feasible plan (no joint
visitation plan, or a PH route that breaks a constraint; the plan file is written in the second case),
4 a flight that did not reach its goal (``soar fly``; every file is written all the same).
"""
from __future__ import annotations

import argparse
import os
import signal
import sys
import threading
from pathlib import Path

from planner.plan import (InfeasibleScenario, load_plan, plan_scenario, require_flyable, route_problems_in,
                          summary_lines, write_plan)
from planner.scenario import ScenarioError, load_scenario
from planner.vsp import SOLVERS, lns_options
from planner.vsp.problem import ProblemTooLarge
from sim.aircraft import AircraftError

EXIT_BAD_INPUT = 2
EXIT_INFEASIBLE = 3
EXIT_FLIGHT_FAILED = 4


def _plan(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    with lns_options(time_limit=args.time_limit, seed=args.seed, iterations=args.iterations):
        document = plan_scenario(scenario, args.solver, args.vsp_only)
    out = Path(args.output) if args.output else Path("out") / scenario.name / "plan.json"
    write_plan(document, out)
    print("\n".join(summary_lines(document) + _large_mission_lines(document)))
    print(f"wrote {out}")
    if args.png:
        from sim.pictures import draw_plan   # matplotlib only when a picture is asked for

        print(f"wrote {draw_plan(scenario, document, args.png, control_polygons=args.control_polygons)}")
    problems = route_problems_in(document)
    for line in problems:
        print(f"route infeasible: {line}", file=sys.stderr)
    return EXIT_INFEASIBLE if problems else 0


def _large_mission_lines(document: dict) -> list[str]:
    """What ``auto`` chose and why, the score against its upper bound, and how the anytime search stopped."""
    vsp = document["vsp"]
    stats, lines = vsp["stats"], [f"  score {vsp['total_score']:g}, unvisited score {vsp['unvisited_score']:g}"]
    if "auto" in stats:
        lines.append(f"  auto chose {stats['auto']['chose']}: {stats['auto']['why']}")
    if "score_bound" in stats:
        lines.append(f"  lns: upper bound on the score {stats['score_bound']:.6g}; {stats['iterations']} iterations, "
                     f"stopped by {stats['stopped_by']}, best after {stats['time_to_best_s']:.2f} s")
    return lines


def _import_top(args: argparse.Namespace) -> int:
    import tomli_w

    from planner.top import TopFormatError, read_top, scenario_document

    try:
        document = scenario_document(read_top(args.file), args.scale)
    except (OSError, TopFormatError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    Path(args.output).write_text(tomli_w.dumps(document), encoding="utf-8")
    print(f"wrote {args.output}: {len(document['glider'])} gliders, {len(document['interest_point'])} interest points")
    return 0


def _add_large_mission_options(plan: argparse.ArgumentParser) -> None:
    plan.add_argument("--time-limit", type=float, metavar="S",
                      help="lns: wall-clock cap in seconds (default 5; runs stopped by it may not reproduce)")
    plan.add_argument("--seed", type=int, help="lns: random seed (default 0)")
    plan.add_argument("--iterations", type=int, help="lns: stop after this many iterations (reproducible)")


def _add_import_top(commands) -> None:
    top = commands.add_parser("import-top", help="convert a Team Orienteering Problem instance into a scenario")
    top.add_argument("file", help="TOP instance (Chao, Golden and Wasil format)")
    top.add_argument("-o", "--output", required=True, help="scenario TOML to write")
    top.add_argument("--scale", type=float, default=100.0, help="metres per TOP unit (default 100)")
    top.set_defaults(run=_import_top)


def _fly(args: argparse.Namespace) -> int:
    from sim.flight import fly_plan
    from sim.record import open_recorders
    from sim.summary import mission_summary, summary_table, write_summary
    from sim.thermals import ThermalField
    from sim.tracks import write_tracks

    mode = args.rerun[0]
    if mode not in ("save", "spawn", "connect", "off") or (mode == "connect") != (len(args.rerun) == 2) \
            or (mode != "connect" and len(args.rerun) != 1):
        print(f"error: --rerun {' '.join(args.rerun)}: give save, spawn, connect ADDR or off", file=sys.stderr)
        return EXIT_BAD_INPUT
    scenario = load_scenario(args.scenario)
    air = ThermalField.from_scenario(args.scenario)
    document = load_plan(args.plan, scenario) if args.plan else plan_scenario(scenario)
    require_flyable(document)
    out = Path(args.output) if args.output else Path("out") / scenario.name
    write_plan(document, out / "plan.json")
    live = tuple(args.rerun) if mode in ("spawn", "connect") else ()
    recorders = open_recorders(out, scenario, document, args.seed, args.scenario, air,
                               "mcap" if mode == "off" else "all", live)
    flights = fly_plan(scenario, document, air, recorders=tuple(recorders))
    summary = mission_summary(scenario, document, flights, args.seed)
    write_summary(summary, out / "summary.json")
    write_tracks(flights, out / "tracks.npz")
    print("\n".join(summary_table(summary)))
    print(f"wrote {out / 'summary.json'}")
    from sim.report import build_report

    print(f"wrote {build_report(out, args.scenario)[1]}")
    return 0 if all(f.outcome == "goal" for f in flights) else EXIT_FLIGHT_FAILED


def _batch(args: argparse.Namespace) -> int:
    from sim.batch import read_results, run_batch

    path = run_batch(args.sweep, args.output or Path("out") / Path(args.sweep).stem, workers=args.workers,
                     scheduler=args.scheduler, dask_local=args.dask_local, record=args.record)
    rows = read_results(path)
    runs = {r["run_id"] for r in rows}
    ok = {r["run_id"] for r in rows} - {r["run_id"] for r in rows if r["outcome"] != "goal"}
    print(f"{len(ok)}/{len(runs)} runs with every glider at its goal; wrote {path}")
    return 0


def _report(args: argparse.Namespace) -> int:
    from sim.report import build_report

    md, page = build_report(args.folder, args.scenario)
    print(f"wrote {md}\nwrote {page}")
    return 0


def _check(args: argparse.Namespace) -> int:
    from sim.record.check import check_run

    lines, complete = check_run(args.folder)
    print("\n".join(lines))
    return 0 if complete else 1


def _polar(args: argparse.Namespace) -> int:
    from planner.aircraft_data import polar_file
    from sim.aircraft import aircraft_dir
    from sim.polar import draw_polar, measure_polar, write_polar

    aircraft_dir(args.aircraft)                       # unknown aircraft: one-line error before any work
    document = measure_polar(args.aircraft, args.bank_limit)
    out = write_polar(document, args.output or polar_file(args.aircraft))
    print(f"{args.aircraft}: best L/D {document['best_glide_ratio']:.2f} at {document['best_glide_speed_mps']:.2f} m/s, "
          f"min sink {document['min_sink_mps']:.3f} m/s at {document['min_sink_speed_mps']:.2f} m/s")
    for turn in document["turn"]:
        print(f"  {turn['bank_deg']:4.0f} deg bank: {turn['speed_mps']:.2f} m/s, sink {turn['sink_mps']:.3f} m/s, "
              f"radius {turn['radius_m']:.1f} m")
    print(f"wrote {out}")
    if args.png:
        print(f"wrote {draw_polar(document, args.png)}")
    return 0


def _field(args: argparse.Namespace) -> int:
    from sim.pictures import draw_field
    from sim.thermals import ThermalField

    scenario = load_scenario(args.scenario)
    field = ThermalField.from_scenario(args.scenario)
    print(f"wrote {draw_field(scenario, field, args.alt, args.png)}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="soar", description="Plan and fly cooperative soaring missions.")
    commands = parser.add_subparsers(dest="command", required=True)
    plan = commands.add_parser("plan", help="plan which glider visits which waypoints, and the routes")
    plan.add_argument("scenario", help="scenario TOML file")
    plan.add_argument("--solver", choices=sorted(SOLVERS), default="auto",
                      help="VSP solver (default: auto = dp while small, else lns)")
    plan.add_argument("-o", "--output", help="plan JSON path (default out/<scenario>/plan.json)")
    plan.add_argument("--vsp-only", action="store_true", help="stop after visitation sequence planning")
    plan.add_argument("--png", help="draw the plan to this PNG file")
    plan.add_argument("--control-polygons", action="store_true", help="draw the Bezier control polygons too")
    _add_large_mission_options(plan)
    plan.set_defaults(run=_plan)
    _add_import_top(commands)
    fly = commands.add_parser("fly", help="plan (or take --plan) and fly every glider in JSBSim")
    fly.add_argument("scenario")
    fly.add_argument("-o", "--output", help="output folder (default out/<scenario>)")
    fly.add_argument("--seed", type=int, default=0, help="recorded with the run (the flight is deterministic)")
    fly.add_argument("--plan", help="fly this plan.json instead of planning")
    fly.add_argument("--rerun", nargs="+", default=["save"], metavar="MODE",
                     help="save (default: flight.rrd only), spawn (also a live viewer), connect ADDR, or off")
    fly.set_defaults(run=_fly)
    batch = commands.add_parser("batch", help="plan and fly every run of a sweep, locally or on Dask")
    batch.add_argument("sweep", help="sweep TOML (runs/sweeps/)")
    batch.add_argument("-o", "--output", help="output folder (default out/<sweep>)")
    batch.add_argument("--workers", type=int, default=os.cpu_count() or 1, help="local process pool size")
    where = batch.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="address of a running Dask scheduler")
    where.add_argument("--dask-local", type=int, metavar="N", help="start a Dask LocalCluster of N workers")
    batch.add_argument("--record", choices=("none", "mcap", "all"), default="mcap")
    batch.set_defaults(run=_batch)
    report = commands.add_parser("report", help="planner-versus-physics energy report of a run folder")
    report.add_argument("folder")
    report.add_argument("--scenario", help="scenario file (default: the one attached to flight.mcap)")
    report.set_defaults(run=_report)
    check = commands.add_parser("check", help="say what a run folder holds and whether its files are complete")
    check.add_argument("folder")
    check.set_defaults(run=_check)
    polar = commands.add_parser("polar", help="measure an aircraft's glide polar by flying it in JSBSim")
    polar.add_argument("aircraft", help="our model (aircraft/NAME) or one shipped with JSBSim, e.g. sgs126")
    polar.add_argument("-o", "--output", help="polar TOML (default aircraft/NAME/polar.toml)")
    polar.add_argument("--png", help="plot the polar to this PNG file")
    polar.add_argument("--bank-limit", type=float, default=30.0, help="bank limit for planning, degrees")
    polar.set_defaults(run=_polar)
    field = commands.add_parser("field", help="draw a scenario's thermal updraft field at a height")
    field.add_argument("scenario")
    field.add_argument("--alt", type=float, required=True, help="height above ground, m")
    field.add_argument("--png", required=True, help="PNG file to write")
    field.set_defaults(run=_field)
    return parser


def _terminate(signum, frame):
    raise SystemExit(128 + signum)           # unwinds through every finally, closing the recorders


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    if threading.current_thread() is threading.main_thread():
        signal.signal(signal.SIGTERM, _terminate)
    try:
        return args.run(args)
    except (ScenarioError, AircraftError, ProblemTooLarge) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except InfeasibleScenario as exc:
        print(f"infeasible: {exc}", file=sys.stderr)
        return EXIT_INFEASIBLE


if __name__ == "__main__":
    sys.exit(main())
