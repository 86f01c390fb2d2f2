"""The layout holds: imports go one way (planner <- sim <- soar), planning never loads JSBSim, the typed plan
round-trips through plan.json, planning does not depend on the BLAS thread count, a plan flies the same whatever
the BLAS kernel, and the built wheel works from outside the checkout."""
from __future__ import annotations

import ast
import json
import os
import platform
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import planner
from planner.plans import plan_from_dict, plan_to_dict, read_plan, write_plan

ROOT = Path(__file__).resolve().parent.parent
DEMO = ROOT / "runs" / "demo.toml"
FORBIDDEN = {"planner": {"sim", "soar", "jsbsim", "mcap", "rerun", "matplotlib", "dask", "pymap3d"},
             "sim": {"soar"}}


def imported_packages(package: str) -> set[tuple[str, str]]:
    """(module file, top-level package imported) for every import statement of a package, lazy ones included."""
    found = set()
    for path in (ROOT / package).rglob("*.py"):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                found |= {(path.name, alias.name.split(".")[0]) for alias in node.names}
            elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                found.add((path.name, node.module.split(".")[0]))
    return found


@pytest.mark.parametrize("package", sorted(FORBIDDEN))
def test_imports_go_one_way(package):
    wrong = {(f, m) for f, m in imported_packages(package) if m in FORBIDDEN[package]}
    assert not wrong, f"{package} imports {sorted(wrong)}"


def test_planning_from_python_leaves_jsbsim_out():
    code = ("import sys, planner; s = planner.load_scenario(sys.argv[1]); p = planner.plan(s); "
            "assert p.routes.feasible; print(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('jsbsim', 'sim', 'soar', 'matplotlib')))")
    out = subprocess.run([sys.executable, "-c", code, str(DEMO)], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"


def test_soar_plan_leaves_jsbsim_out(tmp_path):
    code = ("import sys; from soar.cli import main; assert main(['plan', sys.argv[1], '-o', sys.argv[2]]) == 0; "
            "print('jsbsim' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code, str(DEMO), str(tmp_path / "plan.json")], capture_output=True,
                         text=True, check=True)
    assert out.stdout.strip().splitlines()[-1] == "False"


def test_sim_exports_its_flight_entry_point():
    import sim

    assert sim.fly_plan.__module__ == "sim.flight" and sim.GliderFlight.__module__ == "sim.flight_log"


def test_plan_json_round_trips_into_the_same_types(tmp_path):
    plan = planner.plan(planner.load_scenario(DEMO))
    path = write_plan(plan, tmp_path / "plan.json")
    again = read_plan(path)
    assert again == plan
    assert again.route("g1").legs[0].curve == plan.route("g1").legs[0].curve       # exact, not approximate
    assert json.loads(path.read_text())["format_version"] == 1
    assert plan_from_dict(plan_to_dict(again)) == plan
    vsp_only = planner.plan(planner.load_scenario(DEMO), vsp_only=True)
    assert read_plan(write_plan(vsp_only, tmp_path / "vsp.json")) == vsp_only


def test_a_plan_of_another_format_is_refused(tmp_path):
    plan = planner.plan(planner.load_scenario(DEMO), vsp_only=True)
    document = plan_to_dict(plan) | {"format_version": 0}
    (tmp_path / "old.json").write_text(json.dumps(document))
    with pytest.raises(planner.ScenarioError, match="format_version"):
        read_plan(tmp_path / "old.json")


def _without_timing(path: Path) -> dict:
    document = json.loads(path.read_text())
    document["vsp"]["stats"].pop("time_s")
    document["epp"]["stats"].pop("time_s")
    return document


def test_plan_does_not_depend_on_the_blas_thread_count(tmp_path):
    outputs = []
    for threads in ("1", None):
        env = {k: v for k, v in os.environ.items() if not k.endswith("_NUM_THREADS")}
        if threads:
            env["OPENBLAS_NUM_THREADS"] = env["OMP_NUM_THREADS"] = threads
        out = tmp_path / f"plan-{threads}.json"
        subprocess.run([sys.executable, "-m", "soar", "plan", str(DEMO), "-o", str(out)], env=env, check=True,
                       capture_output=True)
        outputs.append(_without_timing(out))
    assert outputs[0] == outputs[1]


@pytest.mark.flight
@pytest.mark.skipif(platform.machine() != "x86_64", reason="OpenBLAS's x86-64 kernel names")
def test_a_plan_flies_the_same_whatever_blas_kernel_the_cpu_would_pick(tmp_path):
    """OpenBLAS picks its kernels by CPU; forcing older ones (OPENBLAS_CORETYPE) stands in for another CPU family.
    The plan itself may differ between kernels (docs/batches.md), but a plan.json must fly the same, bit for bit:
    the flight's own fits (the local frame, the route's power basis) and the EKF do their arithmetic in floats."""
    scenario = ROOT / "runs" / "checks" / "one_thermal.toml"
    plan = tmp_path / "plan.json"
    write_plan(planner.plan(planner.load_scenario(scenario)), plan)
    tracks = []
    for kernel in (None, "Sandybridge", "Nehalem"):
        env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_CORETYPE"} | (
            {"OPENBLAS_CORETYPE": kernel} if kernel else {})
        out = tmp_path / f"run-{kernel}"
        subprocess.run([sys.executable, "-m", "soar", "fly", str(scenario), "--plan", str(plan), "-o", str(out),
                        "--replan", "off", "--rerun", "off"], env=env, check=True, capture_output=True)
        with np.load(out / "tracks.npz") as npz:
            tracks.append({name: npz[name] for name in npz.files})
    assert len(tracks[0]) > 10
    for other in tracks[1:]:
        assert other.keys() == tracks[0].keys()
        assert all(np.array_equal(other[k], tracks[0][k], equal_nan=True) for k in tracks[0])


@pytest.mark.flight
@pytest.mark.packaging
@pytest.mark.slow
def test_the_wheel_installs_and_flies_the_demo_from_outside_the_checkout(tmp_path):
    """Build the wheel, install it alone into a folder of its own (its dependencies are this interpreter's, in a
    virtual environment or not), and fly the demo with the installed `soar` from a folder that is not the checkout."""
    dist = tmp_path / "dist"
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation", "-q", "-w", str(dist),
                    str(ROOT)], check=True, capture_output=True)
    (wheel,) = dist.glob("coopsoar-*.whl")
    installed = tmp_path / "installed"
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(installed), str(wheel)],
                   check=True, capture_output=True)
    env = os.environ | {"PYTHONPATH": os.pathsep.join(filter(None, (str(installed), os.environ.get("PYTHONPATH"))))}
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    where = subprocess.run([sys.executable, "-c", "import planner, aircraft; print(planner.__file__, aircraft.__file__)"],
                           cwd=elsewhere, env=env, capture_output=True, text=True, check=True).stdout.split()
    assert all(str(installed) in p for p in where), where                # the wheel's copy, not the checkout's
    run = subprocess.run([installed / "bin" / "soar", "fly", str(DEMO), "-o", str(tmp_path / "run"), "--rerun", "off"],
                         cwd=elsewhere, env=env, capture_output=True, text=True)
    assert run.returncode == 0, run.stderr
    assert (tmp_path / "run" / "report.html").exists() and (tmp_path / "run" / "summary.json").exists()


def module_imports(packages: tuple[str, ...] = ("planner", "sim", "soar")) -> dict[str, set[str]]:
    """Each module of these packages (dotted name) and the modules of them it imports anywhere: at the top, in a
    function or under TYPE_CHECKING. ``from a import b`` imports the module ``a.b`` where there is one, else
    ``a``; a relative import is resolved against the importing module."""
    modules = {}
    for package in packages:
        for path in (ROOT / package).rglob("*.py"):
            parts = path.relative_to(ROOT).with_suffix("").parts
            modules[".".join(parts[:-1] if parts[-1] == "__init__" else parts)] = path
    graph = {}
    for name, path in modules.items():
        is_package = path.name == "__init__.py"
        imported = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                imported |= {alias.name for alias in node.names}
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = name.split(".")[: len(name.split(".")) - node.level + is_package]
                    base = ".".join(anchor + ([base] if base else []))
                for alias in node.names:
                    imported.add(f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base)
        graph[name] = {m for m in imported if m in modules and m != name}
    return graph


def test_sim_and_soar_import_the_planner_through_its_api_only():
    """sim and soar import ``planner`` (its __init__, the API) and the subpackages it names as public, never one
    of its internal modules, so that the planner can be reorganised behind its API."""
    allowed = {"planner", *planner.PUBLIC_SUBPACKAGES}
    graph = module_imports()
    public_modules = {m for m in graph if any(m.startswith(f"{p}.") for p in planner.PUBLIC_SUBPACKAGES)}
    wrong = sorted((name, m) for name, imported in graph.items() if name.split(".")[0] in ("sim", "soar")
                   for m in imported if m.startswith("planner") and m not in allowed
                   and not (m in public_modules and m.rsplit(".", 1)[0] in planner.PUBLIC_SUBPACKAGES))
    assert not wrong, f"internal planner modules imported: {wrong}"
    assert set(planner.__all__) <= set(dir(planner)) and len(planner.__all__) == len(set(planner.__all__))


def test_no_module_imports_in_a_cycle():
    """No module of planner, sim or soar imports, directly or through others, a module that imports it back
    (lazy and TYPE_CHECKING imports counted: a cycle hidden in a function is a cycle still)."""
    graph = module_imports()
    cycles = [component for component in strongly_connected(graph) if len(component) > 1]
    assert not cycles, f"import cycles: {cycles}"


def strongly_connected(graph: dict[str, set[str]]) -> list[list[str]]:
    """Tarjan's strongly connected components of a directed graph, iteratively."""
    index, low, on_stack, stack, components, counter = {}, {}, set(), [], [], [0]
    for root in graph:
        if root in index:
            continue
        work = [(root, iter(sorted(graph[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is None:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[node])
                if low[node] == index[node]:
                    component = []
                    while True:
                        member = stack.pop()
                        on_stack.discard(member)
                        component.append(member)
                        if member == node:
                            break
                    components.append(sorted(component))
            elif child not in index:
                index[child] = low[child] = counter[0]
                counter[0] += 1
                stack.append(child)
                on_stack.add(child)
                work.append((child, iter(sorted(graph[child]))))
            elif child in on_stack:
                low[node] = min(low[node], index[child])
    return components
