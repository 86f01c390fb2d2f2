"""Instructions per JSBSim step, harness against bare JSBSim, counted by valgrind's callgrind: the noise-free
companion of ``bench/flight.py``. On our shared 2-core machines a timing swings by tens of percent from one minute
to the next, more than most single changes to the harness gain or lose; an instruction count is the same for the
same code and inputs whatever else the machine does, so a change's effect can be read off in one run.

    python bench/instructions.py [SCENARIO]       (default runs/checks/one_thermal.toml: one glider, ~310 s)

Rows: bare JSBSim; JSBSim with our two flight-control systems engaged; JSBSim given the flight's own writes and
nothing else (``bench/flight.py``'s replay: the harness's floor); the harness without recorders, with each recorder
and with both: so the table says what each part of a step costs in work.

What it counts: each measurement runs in its own process under callgrind twice, once doing the work and once
doing everything but, and the difference is the work's. The harness flies the scenario's plan (the recorders'
set-up excluded, their closing included, as ``bench/flight.py`` times it); JSBSim alone steps the same aircraft,
trimmed, in still air. Python's hashes are fixed (PYTHONHASHSEED), and the set-up's own variation
leaves the counts within about 1 % from run to run. What it does not count: cycles. An instruction of the
interpreter's costs more of them than one of JSBSim's (more branches and memory reads per instruction, and the
Python between navigation ticks evicts JSBSim's working set), so the timed ratio comes out lower than the ratio of
instructions; it is a measure of the work, for comparing commits, not of the speed. It needs ``valgrind`` on the
PATH, and takes ten minutes or so on two cores: callgrind runs code about 50 times slower.
"""
from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SCENARIO = ROOT / "runs" / "checks" / "one_thermal.toml"
BARE_STEPS = 60_000

#: run in a child process: argv = scenario, what (a key of ROWS), work (1: do it, 0: only the set-up)
CHILD = """
import math, sys, tempfile
from pathlib import Path
sys.path.insert(0, {root!r})
sys.path.insert(0, {root!r} + "/bench")
import planner
from planner import ThermalField, load_scenario
from sim.flight import FlightConfig, fly_plan
from sim.guidance import PathAhead
from sim.jsbsim_io import Airframe, InitialState
from sim.params import load_params
from sim.trim import trim_glider
from soar.record.mcap_log import McapRecorder
from soar.record.rerun_log import RerunRecorder

path, what, work = Path(sys.argv[1]), sys.argv[2], sys.argv[3] == "1"
scenario = load_scenario(path)
if what in ("bare", "engaged"):
    airframe = Airframe(scenario.aircraft)
    trim = trim_glider(airframe, InitialState(2000.0, 12.0, 90.0))
    if what == "engaged":                       # the guidance law and the inner loops, on a gentle curve
        params = load_params(scenario.aircraft)
        airframe.engage(params.inner, trim.elevator, airframe.state().pitch_rad, params.guidance)
        airframe.follow(PathAhead(1.0 + 0j, 0.002, 2.0, 0j, math.radians(30.0)), 12.0)
    for _ in range({bare_steps} if work else 0):
        airframe.fdm.run()
    print("steps", {bare_steps})
elif what == "replay":                          # the flight's own writes into JSBSim, without the harness
    from flight import captured_writes, replay
    from sim.flight import start_pilots
    plan, air = planner.plan(scenario), ThermalField.actual(scenario)
    writes, _ = captured_writes(scenario, plan, air, FlightConfig())
    pilots = start_pilots(scenario, plan, air, FlightConfig())
    if work:
        replay(pilots, writes)
        print("steps", sum(args[0] for log in writes for name, args in log if name == "run"))
else:
    plan, air = planner.plan(scenario), ThermalField.actual(scenario)
    with tempfile.TemporaryDirectory() as folder:
        recorders = []
        if what in ("mcap", "both"):
            recorders.append(McapRecorder(Path(folder) / "b.mcap", scenario, plan, 0, path, air))
        if what in ("rerun", "both"):
            recorders.append(RerunRecorder(Path(folder) / "b.rrd", scenario, plan, 0, air))
        if work:
            flights = fly_plan(scenario, plan, air, recorders=tuple(recorders))
            print("steps", sum(f.steps for f in flights))
        else:
            for recorder in recorders:
                recorder.close()
"""

ROWS = {"bare": "bare JSBSim (fdm.run only)",
        "engaged": "JSBSim with the guidance law and the inner loops engaged (fdm.run only)",
        "replay": "JSBSim as the harness drives it (the flight's own writes replayed, bench/flight.py)",
        "none": "harness without recorders",
        "mcap": "harness with the MCAP recorder",
        "rerun": "harness with the Rerun recorder",
        "both": "harness with both recorders (what bench/flight.py times)"}


def instructions(scenario: Path, what: str, work: bool) -> tuple[int, int]:
    """(instructions, steps) of one child run under callgrind."""
    child = CHILD.format(root=str(ROOT), bare_steps=BARE_STEPS)
    run = subprocess.run(["valgrind", "--tool=callgrind", "--callgrind-out-file=/dev/null", sys.executable, "-c", child,
                          str(scenario), what, "1" if work else "0"], capture_output=True, text=True, check=True,
                         env=os.environ | {"PYTHONHASHSEED": "0"})     # the same hashes: the same count
    refs = re.search(r"I\s+refs:\s+([\d,]+)", run.stderr)
    steps = re.search(r"steps (\d+)", run.stdout)
    return int(refs.group(1).replace(",", "")), int(steps.group(1)) if steps else 0


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenario", nargs="?", type=Path, default=SCENARIO)
    args = parser.parse_args()
    if shutil.which("valgrind") is None:
        sys.exit("bench/instructions.py needs valgrind (Debian: apt-get install valgrind)")
    runs = [(what, work) for what in ROWS for work in (True, False)]
    with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as pool:    # counts do not depend on the load
        counts = dict(zip(runs, pool.map(lambda run: instructions(args.scenario, *run), runs)))
    per_step = {what: (counts[what, True][0] - counts[what, False][0]) / counts[what, True][1] for what in ROWS}
    print(f"{args.scenario.name}: instructions per 120 Hz step (callgrind)\n")
    print("| | instructions per step | against bare |")
    print("|---|---|---|")
    for what, label in ROWS.items():
        print(f"| {label} | {per_step[what]:,.0f} | {per_step[what] / per_step['bare']:.2f} |")
    print(f"\nratio bare / harness with both recorders: {per_step['bare'] / per_step['both']:.3f} (of instructions, "
          f"not of time: see the docstring)")


if __name__ == "__main__":
    main()
