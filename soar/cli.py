"""The ``soar`` command line.

Exit status: 0 success, 1 ``soar check``/``soar report`` found damaged or missing files, 2 bad input (one line
naming file, field and value; also an output that cannot be written, a problem too large for the solver, an
output folder holding an earlier run without ``--overwrite``), 3 no feasible plan (no joint visitation plan, or
a PH route that breaks a constraint; the plan file is written in the second case), 4 a flight that did not reach
its goal (``soar fly``; every file is written all the same), 5 some ``soar batch`` run failed (an error row,
run again by the same command; landing out is a result, not a failure), 6 a recording failed (``soar fly``:
flight.mcap or flight.rrd could not be written, one line each naming it; the flight, summary.json, the report
and the IGC files are written all the same; a live viewer that does not answer is only a warning, and the
recording goes to flight.rrd), 70 an internal error (a bug: one line,
the traceback with COOPSOAR_DEBUG=1), 130 Ctrl-C,
143 SIGTERM (one line each; the recordings are closed first).
"""
from __future__ import annotations

import time

STARTED = time.perf_counter()         # before the imports below (numpy, scipy, the planner): they count too

import argparse  # noqa: E402
import math  # noqa: E402
import os  # noqa: E402
import signal  # noqa: E402
import sys  # noqa: E402
import threading  # noqa: E402
from pathlib import Path  # noqa: E402

import planner  # noqa: E402
from planner import InfeasibleScenario, PolarError, ScenarioError, route_problems, summary_lines, write_plan  # noqa: E402
from planner.vsp import SOLVERS, ProblemTooLarge, lns_options  # noqa: E402
from sim.params import AircraftError, check_flyable  # noqa: E402
from soar.formats.cup import load_scenario, scenario_digest  # noqa: E402

EXIT_DAMAGED = 1
EXIT_BAD_INPUT = 2
EXIT_INFEASIBLE = 3
EXIT_FLIGHT_FAILED = 4
EXIT_RUNS_FAILED = 5
EXIT_RECORDER_FAILED = 6
EXIT_INTERNAL = 70
REFUSED = (ScenarioError, AircraftError, PolarError, ProblemTooLarge, InfeasibleScenario)   # one line, no traceback


def _plan(args: argparse.Namespace) -> int:
    stages = [("start-up and imports", time.perf_counter() - STARTED)]
    started = time.perf_counter()
    scenario = load_scenario(args.scenario)
    check_flyable(scenario.aircraft)            # what soar fly would reject, soar plan rejects too
    stages.append(("reading and checking the scenario", time.perf_counter() - started))
    started = time.perf_counter()
    with lns_options(time_limit=args.time_limit, seed=args.seed, iterations=args.iterations):
        result = planner.plan(scenario, args.solver, args.vsp_only)
    stages += _planning_stages(result, time.perf_counter() - started)
    started = time.perf_counter()
    out = Path(args.output) if args.output else Path("out") / scenario.name / "plan.json"
    write_plan(result, out, scenario_digest(args.scenario))
    stages.append(("writing plan.json", time.perf_counter() - started))
    print("\n".join(summary_lines(result) + _large_mission_lines(result)))
    print("stages: " + ", ".join(f"{what} {seconds:.2f} s" for what, seconds in stages)
          + f"; {time.perf_counter() - STARTED:.2f} s in all")
    print(f"wrote {out}")
    if args.png:
        from soar.pictures import draw_plan  # matplotlib only when a picture is asked for

        print(f"wrote {draw_plan(scenario, result, args.png, control_polygons=args.control_polygons)}")
    problems = route_problems(result)
    for line in problems:
        print(f"route infeasible: {line}", file=sys.stderr)
    return EXIT_INFEASIBLE if problems else 0


def _planning_stages(plan, seconds: float) -> list[tuple[str, float]]:
    """Planning's wall time in parts: VSP's search, EPP's paths, and the rest (the costs, the energy model's rounds
    of planning again, the risk assessment), which is planning's time less the two."""
    vsp = float(plan.visits.stats.get("time_s", 0.0))
    epp = float(plan.routes.time_s) if plan.routes is not None else 0.0
    return [("VSP search", vsp), ("EPP paths", epp), ("the rest of planning (costs, rounds, risk)",
                                                        max(seconds - vsp - epp, 0.0))]


def _large_mission_lines(plan) -> list[str]:
    """What ``auto`` chose and why, the score against its upper bound, and how the anytime search stopped."""
    visits, stats = plan.visits, plan.visits.stats
    lines = [f"  score {visits.total_score:g}, unvisited score {visits.unvisited_score:g}"]
    if "auto" in stats:
        lines.append(f"  auto chose {stats['auto']['chose']}: {stats['auto']['why']}")
    if "score_bound" in stats:
        lines.append(f"  lns: upper bound on the score {stats['score_bound']:.6g}; {stats['iterations']} iterations, "
                     f"stopped by {stats['stopped_by']}, best after {stats['time_to_best_s']:.2f} s")
    return lines


def _import_top(args: argparse.Namespace) -> int:
    import tomli_w

    from planner import TopFormatError, read_top, scenario_document

    try:
        document = scenario_document(read_top(args.file), args.scale, args.file)
    except (OSError, UnicodeDecodeError, TopFormatError) as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    Path(args.output).parent.mkdir(parents=True, exist_ok=True)
    Path(args.output).write_text(tomli_w.dumps(document), encoding="utf-8")
    print(f"wrote {args.output}: {len(document['glider'])} gliders, {len(document['interest_point'])} interest points")
    return 0


def _add_large_mission_options(plan: argparse.ArgumentParser) -> None:
    plan.add_argument("--time-limit", type=positive_number, metavar="S",
                      help="lns: wall-clock cap in seconds (default 5; runs stopped by it may not reproduce)")
    plan.add_argument("--seed", type=seed_number, help="lns: random seed (default 0)")
    plan.add_argument("--iterations", type=positive_integer, help="lns: stop after this many iterations (reproducible)")


def _number(text: str, low: float = 0.0, high: float = math.inf, low_included: bool = False) -> float:
    """An option's finite number in (low, high), or [low, high) with ``low_included``; anything else is an
    ArgumentTypeError, which argparse reports in one line with exit 2."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    above = value >= low if low_included else value > low
    if not (math.isfinite(value) and above and value < high):
        bounds = f"{'>=' if low_included else '>'} {low:g}" + (f" and < {high:g}" if math.isfinite(high) else "")
        raise argparse.ArgumentTypeError(f"{text!r} must be a finite number {bounds}")
    return value


def positive_number(text: str) -> float:
    return _number(text)


def height_number(text: str) -> float:
    return _number(text, low_included=True)


def bank_angle(text: str) -> float:
    return _number(text, high=90.0)


def _integer(text: str, low: int, high: int | None = None) -> int:
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a whole number") from None
    if value < low or (high is not None and value > high):
        raise argparse.ArgumentTypeError(f"{text!r} must be {low} or more" if high is None
                                         else f"{text!r} must be from {low} to {high}")
    return value


def positive_integer(text: str) -> int:
    return _integer(text, 1)


def seed_number(text: str) -> int:
    """A seed: 0 to 2**32 - 1 (what every random generator of ours takes)."""
    return _integer(text, 0, 2 ** 32 - 1)


def _add_import_top(commands) -> None:
    top = commands.add_parser("import-top", help="convert a Team Orienteering Problem instance into a scenario")
    top.add_argument("file", help="TOP instance (Chao, Golden and Wasil format)")
    top.add_argument("-o", "--output", required=True, help="scenario TOML to write")
    top.add_argument("--scale", type=positive_number, default=100.0, help="metres per TOP unit (default 100)")
    top.set_defaults(run=_import_top)


def _fly(args: argparse.Namespace) -> int:
    from soar.mission import planned_here, run_mission
    from soar.report import build_report
    from soar.summary import summary_table

    mode, live = args.rerun
    if (problem := environment_problem()) is not None:
        print(f"error: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = Path(args.output) if args.output else Path("out") / load_scenario(args.scenario).name
    plan = args.plan or planned_here(out, scenario_digest(args.scenario))
    if plan is not None and args.plan is None:
        print(f"flying {plan}, which soar plan wrote for this scenario"
              + ("" if args.replan == "off" else " (replanning in flight from there)"))
    problems: list[str] = []

    def report(result) -> None:                        # part of the run: written before the run counts as complete
        tracks = {f.id: f.records for f in result.flights}            # just flown: no need to read the MCAP back
        problems.extend(build_report(result.folder, args.scenario, with_problems=True, tracks=tracks)[2])

    result = run_mission(args.scenario, out, args.seed, plan, "mcap" if mode == "off" else "all", live,
                         overwrite=args.overwrite, replan=args.replan == "on",
                         share_thermals=args.share_thermals == "on", then=report)
    print("\n".join(summary_table(result.summary)))
    for loss in result.summary.separation_losses:
        print(f"warning: separation lost between {' and '.join(loss['gliders'])} at t = {loss['t']:.1f} s "
              f"(closest {loss['horizontal_m']:.0f} m apart, {loss['vertical_m']:.0f} m above each other, "
              f"{' / '.join(loss['modes'])})", file=sys.stderr)
    print(f"wrote {out / 'summary.json'}")
    for line in problems:
        print(f"report: {line}", file=sys.stderr)
    print(f"wrote {out / 'report.html'}")
    for line in result.recorder_failures:
        print(f"error: recording failed: {line}", file=sys.stderr)
    if result.recorder_failures:
        return EXIT_RECORDER_FAILED
    return 0 if result.all_at_goal else EXIT_FLIGHT_FAILED


FLY_EXIT_STATUS = ("exit status: 0 every glider at its goal, 2 bad input, 3 no feasible plan, 4 a glider not at its "
                   "goal, 6 a recording (flight.mcap or flight.rrd) failed: every other file is written, and stderr "
                   "names it. A live viewer (--rerun spawn or connect) that does not answer is a warning: the "
                   "recording goes to flight.rrd.")
RERUN_MODES = ("save", "spawn", "connect ADDR", "off")


def rerun_mode(text: str) -> tuple[str, tuple]:
    """``--rerun``'s value as (mode, what the recorder streams live to); ``connect ADDR`` arrives as one value
    (``joined_rerun``). ADDR is HOST:PORT or a rerun URL (rerun+http://HOST:PORT/proxy), checked here, before
    anything is written."""
    mode, _, address = text.partition(" ")
    if mode in ("save", "off") and not address:
        return mode, ()
    if mode == "spawn" and not address:
        return mode, ("spawn",)
    if mode == "connect" and address:
        return mode, ("connect", rerun_address(address))
    raise argparse.ArgumentTypeError(f"{text!r}: give one of {', '.join(RERUN_MODES)}")


def rerun_address(text: str) -> str:
    """The viewer's URL for ``--rerun connect`` (HOST:PORT becomes rerun+http://HOST:PORT/proxy); a value that is
    not one, however malformed (an unclosed IPv6 bracket, no port), is a one-line usage error."""
    from urllib.parse import urlsplit

    url = text if "://" in text else f"rerun+http://{text}/proxy"
    try:
        parts = urlsplit(url)
        scheme, host, port = parts.scheme, parts.hostname, parts.port
    except ValueError:
        scheme = host = port = None
    if scheme not in ("rerun", "rerun+http", "rerun+https") or not host or port is None:
        raise argparse.ArgumentTypeError(f"connect {text!r}: give the viewer's HOST:PORT (e.g. 127.0.0.1:9876) or "
                                         "its URL rerun+http://HOST:PORT/proxy")
    return url


def joined_rerun(argv: list[str]) -> list[str]:
    """``--rerun connect ADDR`` made one value, so that ``--rerun`` takes exactly one and never the scenario."""
    argv = list(argv)
    for i in range(len(argv) - 2):
        if argv[i] == "--rerun" and argv[i + 1] == "connect" and not argv[i + 2].startswith("-"):
            argv[i + 1:i + 3] = [f"connect {argv[i + 2]}"]
            break
    return argv


#: Environment settings read as numbers: each a finite number > 0 when set.
NUMERIC_ENVIRONMENT = ("COOPSOAR_RRD_FLUSH_S",)


def environment_problem() -> str | None:
    """What is wrong with a numeric environment setting, or None: checked before a flight writes anything."""
    for name in NUMERIC_ENVIRONMENT:
        text = os.environ.get(name)
        if text is None:
            continue
        try:
            positive_number(text)
        except argparse.ArgumentTypeError as exc:
            return f"environment {name}={text!r}: {str(exc).removeprefix(repr(text) + ' ')}"
    return None


def _batch(args: argparse.Namespace) -> int:
    from soar.batch import read_results, run_batch

    if (problem := environment_problem()) is not None:
        print(f"error: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT

    path = run_batch(args.sweep, args.output or Path("out") / Path(args.sweep).stem, workers=args.workers,
                     scheduler=args.scheduler, dask_local=args.dask_local, record=args.record,
                     overwrite=args.overwrite)
    rows = read_results(path)
    runs = {r["run_id"] for r in rows}
    ok = {r["run_id"] for r in rows} - {r["run_id"] for r in rows if r["outcome"] != "goal"}
    failed = {r["run_id"] for r in rows if r["outcome"] == "error"}
    print(f"{len(ok)}/{len(runs)} runs with every glider at its goal; wrote {path}")
    if failed:
        print(f"error: {len(failed)}/{len(runs)} runs failed (their rows hold the error; the same command runs them "
              f"again), e.g. {sorted(failed)[0]}", file=sys.stderr)
        return EXIT_RUNS_FAILED
    return 0


def _report(args: argparse.Namespace) -> int:
    from soar.report import build_report

    if (problem := folder_problem(args.folder)) is not None:
        print(f"error: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    md, page, problems = build_report(args.folder, args.scenario, with_problems=True)
    for line in problems:
        print(f"report: {line}", file=sys.stderr)
    print(f"wrote {md}\nwrote {page}")
    return EXIT_DAMAGED if problems else 0


def _check(args: argparse.Namespace) -> int:
    from soar.record.check import check_run

    if (problem := folder_problem(args.folder)) is not None:
        print(f"error: {problem}", file=sys.stderr)
        return EXIT_BAD_INPUT
    lines, complete = check_run(args.folder)
    print("\n".join(lines))
    return 0 if complete else 1


def folder_problem(folder: str) -> str | None:
    """Why a run folder given to check or report is not one (bad input, exit 2), or None."""
    path = Path(folder)
    if path.is_dir():
        return None
    return f"{folder}: not a folder (give a run folder)" if path.exists() else f"{folder}: no such folder"


def _polar(args: argparse.Namespace) -> int:
    from planner import polar_file
    from sim.params import aircraft_dir
    from sim.polar import measure_polar
    from soar.pictures import draw_polar

    aircraft_dir(args.aircraft)                       # unknown aircraft: one-line error before any work
    document = measure_polar(args.aircraft, args.bank_limit)
    out = write_polar(document, args.output or f"polar-{args.aircraft}.toml")   # never into the installed package
    print(f"{args.aircraft}: best L/D {document['best_glide_ratio']:.2f} at {document['best_glide_speed_mps']:.2f} m/s, "
          f"min sink {document['min_sink_mps']:.3f} m/s at {document['min_sink_speed_mps']:.2f} m/s")
    for turn in document["turn"]:
        print(f"  {turn['bank_deg']:4.0f} deg bank: {turn['speed_mps']:.2f} m/s, sink {turn['sink_mps']:.3f} m/s, "
              f"radius {turn['radius_m']:.1f} m")
    print(f"wrote {out.resolve()}" + ("" if args.output else f" (the planner reads {polar_file(args.aircraft)})"))
    if args.png:
        print(f"wrote {draw_polar(document, args.png)}")
    return 0


def write_polar(document: dict, path: str | Path) -> Path:
    """polar.toml, with a header saying where it comes from."""
    import tomli_w

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    header = (f"# Glide polar of {document['aircraft']}, measured by `soar polar {document['aircraft']}` "
              "(flown in JSBSim; do not edit by hand)\n")
    path.write_text(header + tomli_w.dumps(document), encoding="utf-8")
    return path


def _field(args: argparse.Namespace) -> int:
    from planner import ThermalField
    from soar.pictures import draw_field

    scenario = load_scenario(args.scenario)
    field = ThermalField.of(scenario)
    png = Path(args.png)
    if png.is_dir():                      # a folder: the picture goes into it
        png = png / f"field-{scenario.name}-{args.alt:g}m.png"
    elif not png.suffix:                  # the name matplotlib would give it
        png = png.with_name(png.name + ".png")
    print(f"wrote {draw_field(scenario, field, args.alt, png)}")
    return 0


def _export_waypoints(args: argparse.Namespace) -> int:
    from sim.geodesy import DEFAULT_ORIGIN, LocalFrame
    from soar.formats.cup import scenario_points, write_cup

    scenario = load_scenario(args.scenario)
    frame = LocalFrame(*(scenario.origin or DEFAULT_ORIGIN))
    print(f"wrote {write_cup(args.output, scenario_points(scenario, frame.to_geodetic))}")
    return 0


def _export_mission(args: argparse.Namespace) -> int:
    from planner import plan_to_dict, read_plan
    from sim.geodesy import DEFAULT_ORIGIN, LocalFrame
    from soar.formats.mission import export_missions

    scenario = load_scenario(args.scenario)
    plan = read_plan(args.plan, scenario)
    if plan.routes is None:
        raise ScenarioError(args.plan, "epp", None, "missing: the plan has no routes to export (planned with "
                            "--vsp-only?)")
    problems = route_problems(plan) + below_ground(plan)
    if problems:
        raise InfeasibleScenario(f"{args.plan}: not exported, the plan is infeasible: " + "; ".join(problems))
    frame = LocalFrame(*(scenario.origin or DEFAULT_ORIGIN))
    for glider, points, qgc, wpl in export_missions(plan_to_dict(plan), scenario, Path(args.output),
                                                    frame.to_geodetic, args.tolerance):
        print(f"{glider}: {points} route points within {args.tolerance:g} m; wrote {qgc} and {wpl}")
    return 0


def below_ground(plan) -> list[str]:
    """A line per route whose predicted height goes below the ground (an autopilot would be sent there)."""
    return [f"glider {route.id}: predicted height down to {route.prediction.lowest_height_m:.1f} m, below the ground"
            for route in plan.routes.gliders
            if route.prediction is not None and route.prediction.lowest_height_m < 0.0]


def mission_tolerance(text: str) -> float:
    from soar.formats.mission import WPL_QUANTUM_M

    return _number(text, low=2 * WPL_QUANTUM_M, low_included=True)     # what the WPL file's rounding leaves


#: The scenarios and sweeps shipped with the package: runs/ of the checkout (soar/examples links to it).
EXAMPLES = Path(__file__).resolve().parent / "examples"


def example_names() -> dict[str, Path]:
    """Each shipped example's name (its file's stem) and file, relative to EXAMPLES."""
    return {path.stem: path.relative_to(EXAMPLES) for path in sorted(EXAMPLES.rglob("*.toml"))}


def example_files(name: str) -> list[Path]:
    """The files of example ``name``, relative to EXAMPLES: the scenario, or a sweep and the scenarios it names."""
    import tomllib

    path = example_names()[name]
    files = [path]
    if path.parts[0] == "sweeps":
        sweep = tomllib.loads((EXAMPLES / path).read_text(encoding="utf-8"))["sweep"]
        for ref in [sweep["base"]] if "base" in sweep else sweep["scenarios"]:
            files.append(Path(os.path.normpath(path.parent / ref)))
    return files


def _example(args: argparse.Namespace) -> int:
    names = example_names()
    if args.name is None:
        print("examples: " + ", ".join(names) + " (soar example NAME [-o DIR] writes one)")
        return 0
    if args.name not in names:
        import difflib

        close = difflib.get_close_matches(args.name, names, n=1)
        hint = f" (did you mean {close[0]!r}?)" if close else f" (one of: {', '.join(names)})"
        print(f"error: example {args.name!r}: no such example{hint}", file=sys.stderr)
        return EXIT_BAD_INPUT
    out = Path(args.output)
    files = example_files(args.name)
    for rel in files:                              # nothing written when any would replace a different file
        target = out / rel
        if target.exists() and target.read_bytes() != (EXAMPLES / rel).read_bytes():
            print(f"error: {target}: exists and differs from the example (move it, or give another -o)",
                  file=sys.stderr)
            return EXIT_BAD_INPUT
    for rel in files:
        (out / rel).parent.mkdir(parents=True, exist_ok=True)
        (out / rel).write_bytes((EXAMPLES / rel).read_bytes())
        print(f"wrote {out / rel}")
    first = out / files[0]
    print(f"next: soar {'batch' if files[0].parts[0] == 'sweeps' else 'fly'} {first}")
    return 0


class Parser(argparse.ArgumentParser):
    """argparse with its errors in one line (usage left to -h), exit 2 as ever."""

    def error(self, message: str):
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {message} ({self.prog} -h lists the options)\n")

    def parse_known_args(self, args=None, namespace=None):
        for arg in args or ():                     # argparse drops a value of "--" unconverted (--seed=-- is [])
            option, equals, value = str(arg).partition("=")
            if option.startswith("--") and equals and value == "--":
                self.error(f"argument {option}: {value!r} is not a value")
        return super().parse_known_args(args, namespace)


def version() -> str:
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed("coopsoar")
    except PackageNotFoundError:
        return "unknown (not installed)"


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="soar", description="Plan and fly cooperative soaring missions.")
    parser.add_argument("--version", action="version", version=f"coopsoar {version()}")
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
    fly = commands.add_parser("fly", help="plan (or take --plan) and fly every glider in JSBSim", epilog=FLY_EXIT_STATUS)
    fly.add_argument("scenario")
    fly.add_argument("-o", "--output", help="output folder (default out/<scenario>)")
    fly.add_argument("--seed", type=seed_number, default=0,
                     help="seeds the sensors' noise (the same seed gives the same flight)")
    fly.add_argument("--plan", help="fly this plan.json instead of planning (default: the folder's plan.json when "
                                    "soar plan wrote it for this very scenario, else a new plan)")
    fly.add_argument("--replan", choices=["on", "off"], default="on",
                     help="replan in flight on what the team learns (default on)")
    fly.add_argument("--share-thermals", choices=["on", "off"], default="on",
                     help="one thermal map for the team (default on); off: each glider replans on its own")
    fly.add_argument("--overwrite", action="store_true",
                     help="replace an earlier run in the output folder (without it, such a folder is refused)")
    fly.add_argument("--rerun", type=rerun_mode, default=("save", ()), metavar="MODE",
                     help="save (default: flight.rrd only), spawn (also a live viewer), connect ADDR (also stream "
                          "to the viewer at HOST:PORT), or off (no .rrd; flight.mcap is always written)")
    fly.set_defaults(run=_fly)
    batch = commands.add_parser("batch", help="plan and fly every run of a sweep, locally or on Dask")
    batch.add_argument("sweep", help="sweep TOML (runs/sweeps/)")
    batch.add_argument("-o", "--output", help="output folder (default out/<sweep>)")
    batch.add_argument("--workers", type=positive_integer, default=os.cpu_count() or 1, help="local process pool size")
    where = batch.add_mutually_exclusive_group()
    where.add_argument("--scheduler", help="address of a running Dask scheduler")
    where.add_argument("--dask-local", type=positive_integer, metavar="N",
                       help="start a Dask LocalCluster of N workers")
    batch.add_argument("--record", choices=("none", "mcap", "all"), default="mcap",
                       help="what each run records: none (summary.json and tracks.npz only; the fastest), mcap "
                            "(also flight.mcap, which soar report reads; the default) or all (also flight.rrd for "
                            "the Rerun viewer)")
    batch.add_argument("--overwrite", action="store_true",
                       help="replace the batch of another sweep in the output folder, flying every run again "
                            "(without it, such a folder is refused)")
    batch.set_defaults(run=_batch)
    report = commands.add_parser("report", help="planner-versus-physics energy report of a run folder")
    report.add_argument("folder")
    report.add_argument("--scenario", help="scenario file (default: the one attached to flight.mcap)")
    report.set_defaults(run=_report)
    check = commands.add_parser("check", help="say what a run folder holds and whether its files are complete")
    check.add_argument("folder")
    check.set_defaults(run=_check)
    polar = commands.add_parser("polar", help="measure an aircraft's glide polar by flying it in JSBSim")
    polar.add_argument("aircraft", help="one of our models (aircraft/NAME), e.g. coopsoar-uav or sgs126")
    polar.add_argument("-o", "--output", help="polar TOML to write (default polar-NAME.toml in the current folder; "
                                              "the planner reads aircraft/NAME/polar.toml)")
    polar.add_argument("--png", help="plot the polar to this PNG file")
    polar.add_argument("--bank-limit", type=bank_angle, default=30.0, help="bank limit for planning, degrees")
    polar.set_defaults(run=_polar)
    field = commands.add_parser("field", help="draw a scenario's thermal updraft field at a height")
    field.add_argument("scenario")
    field.add_argument("--alt", type=height_number, required=True, help="height above ground, m")
    field.add_argument("--png", required=True, help="PNG file to write")
    field.set_defaults(run=_field)
    waypoints = commands.add_parser("export-waypoints", help="write a scenario's points as a SeeYou .cup file")
    waypoints.add_argument("scenario")
    waypoints.add_argument("-o", "--output", required=True, help="CUP file to write")
    waypoints.set_defaults(run=_export_waypoints)
    mission = commands.add_parser("export-mission", help="write each glider's route as QGroundControl missions")
    mission.add_argument("plan", help="plan.json (of a run folder, or from soar plan)")
    mission.add_argument("--scenario", required=True, help="the scenario the plan was made for")
    mission.add_argument("-o", "--output", required=True, help="folder for <glider>.plan and <glider>.waypoints")
    mission.add_argument("--tolerance", type=mission_tolerance, default=2.0,
                         help="cross-track tolerance of the sampling, m (at least 0.2)")
    mission.set_defaults(run=_export_mission)
    example = commands.add_parser("example", help="write a shipped scenario or sweep (with its scenarios) to a folder")
    example.add_argument("name", nargs="?", help="e.g. demo, s1, one_thermal, ci-smoke (without it: list them)")
    example.add_argument("-o", "--output", default=".", help="folder to write into (default: the current one)")
    example.set_defaults(run=_example)
    return parser


class Interrupted(BaseException):
    """Ctrl-C or SIGTERM: unwinds through every finally (closing the recorders), then exits 128 + signal."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


def _terminate(signum, frame):
    raise Interrupted(signum)


def _install_signals() -> None:
    if threading.current_thread() is not threading.main_thread():
        return
    signal.signal(signal.SIGTERM, _terminate)
    if signal.getsignal(signal.SIGINT) is signal.default_int_handler:    # not when started with SIGINT ignored
        signal.signal(signal.SIGINT, _terminate)


def refused(exc: Exception) -> int:
    """Say in one line on stderr why a bad input or a mission that cannot be flown is refused (``REFUSED``), and
    give its exit code."""
    if isinstance(exc, InfeasibleScenario):
        print(f"infeasible: {one_line(exc)}", file=sys.stderr)
        return EXIT_INFEASIBLE
    print(f"error: {one_line(exc)}", file=sys.stderr)
    return EXIT_BAD_INPUT


def one_line(exc: BaseException) -> str:
    """The error's text with its whitespace collapsed: everything the CLI (and a bench) reports is one line."""
    return " ".join(str(exc).split())


def _os_error(exc: OSError) -> str:
    where = f"{exc.filename}: " if exc.filename else ""
    return f"error: {where}{exc.strerror or one_line(exc)}"


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(joined_rerun(sys.argv[1:] if argv is None else argv))   # SystemExit 2 if bad
    os.environ.setdefault("RUST_LOG", "off")      # Rerun's own log lines: our errors are one line, said below
    _install_signals()
    try:
        return args.run(args)
    except REFUSED as exc:
        return refused(exc)
    except BrokenPipeError:                        # stdout closed early (soar check DIR | head): not an error
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except OSError as exc:                         # a full disk, -o under a file, a folder we may not write
        print(_os_error(exc), file=sys.stderr)
        return EXIT_BAD_INPUT
    except MemoryError:
        print("error: out of memory (set COOPSOAR_MEMORY_LIMIT_GB lower, or plan fewer waypoints)", file=sys.stderr)
        return EXIT_BAD_INPUT
    except (Interrupted, KeyboardInterrupt) as exc:
        signum = getattr(exc, "signum", signal.SIGINT)
        name = "interrupted (Ctrl-C)" if signum == signal.SIGINT else f"terminated ({signal.Signals(signum).name})"
        print(f"{name}: stopped; files written so far are closed (soar check shows what they hold)", file=sys.stderr)
        return 128 + signum
    except Exception as exc:                       # a bug: one line, and the traceback when asked for
        if os.environ.get("COOPSOAR_DEBUG"):
            raise
        print(f"internal error: {type(exc).__name__}: {one_line(exc)[:300]} (COOPSOAR_DEBUG=1 shows the "
              "traceback; please report it)", file=sys.stderr)
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
