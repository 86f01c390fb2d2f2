"""The ``soar`` command line.

Exit status: 0 success, 2 bad input (one line naming file, field and value), 3 no feasible plan.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from planner.plan import InfeasibleScenario, plan_document, summary_lines, write_plan
from planner.scenario import ScenarioError, load_scenario
from planner.vsp import SOLVERS, plan_visits

EXIT_BAD_INPUT = 2
EXIT_INFEASIBLE = 3


def _plan(args: argparse.Namespace) -> int:
    scenario = load_scenario(args.scenario)
    visit_plan = plan_visits(scenario, args.solver)
    document = plan_document(scenario, visit_plan, args.solver)
    out = Path(args.output) if args.output else Path("out") / scenario.name / "plan.json"
    write_plan(document, out)
    print("\n".join(summary_lines(document)))
    print(f"wrote {out}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="soar", description="Plan and fly cooperative soaring missions.")
    commands = parser.add_subparsers(dest="command", required=True)
    plan = commands.add_parser("plan", help="plan which glider visits which waypoints, and the routes")
    plan.add_argument("scenario", help="scenario TOML file")
    plan.add_argument("--solver", choices=sorted(SOLVERS), default="auto", help="VSP solver (default: auto = dp)")
    plan.add_argument("-o", "--output", help="plan JSON path (default out/<scenario>/plan.json)")
    plan.add_argument("--vsp-only", action="store_true", help="stop after visitation sequence planning")
    plan.set_defaults(run=_plan)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except InfeasibleScenario as exc:
        print(f"infeasible: {exc}", file=sys.stderr)
        return EXIT_INFEASIBLE


if __name__ == "__main__":
    sys.exit(main())
