"""EPP routes of the section 3.5 scenarios, checked from plan.json's control points alone (plain Bezier
numerics, independent of the PH code), and honest reporting of routes that cannot meet the bound."""
from __future__ import annotations

import cmath
import json
import math
from pathlib import Path

import numpy as np
import pytest

from planner.epp import RouteProblem, compass_to_complex, kappa_max, optimise_route
from planner.ph import bernstein
from planner.scenario import load_scenario
from soar.cli import main

THESIS = Path(__file__).resolve().parent.parent / "runs" / "thesis"


@pytest.fixture(scope="module", params=["s1", "s2", "s3"])
def planned(request, tmp_path_factory):
    out = tmp_path_factory.mktemp(request.param) / "plan.json"
    png = out.with_suffix(".png")
    assert main(["plan", str(THESIS / f"{request.param}.toml"), "-o", str(out), "--png", str(png)]) == 0
    return load_scenario(THESIS / f"{request.param}.toml"), json.loads(out.read_text()), png


def bezier(cp: np.ndarray, t: np.ndarray):
    """Point, first and second derivative of a quintic Bezier curve from its control points."""
    z = cp[:, 0] + 1j * cp[:, 1]
    d1, d2 = 5 * np.diff(z), 20 * np.diff(z, 2)
    return bernstein.evaluate(z, t), bernstein.evaluate(d1, t), bernstein.evaluate(d2, t)


def curvature(cp: np.ndarray, t: np.ndarray) -> np.ndarray:
    _, d1, d2 = bezier(cp, t)
    return (d1.real * d2.imag - d1.imag * d2.real) / np.abs(d1) ** 3


def test_routes_respect_the_curvature_bound_everywhere(planned):
    scenario, doc, _ = planned
    limit = kappa_max(scenario.planner.bank_limit_deg, scenario.planner.cruise_speed_mps)
    assert doc["epp"]["kappa_max"] == pytest.approx(limit)
    t = np.linspace(0.0, 1.0, 20_001)
    for glider in doc["epp"]["gliders"]:
        assert glider["feasible"] and glider["energy_feasible"]
        for leg in glider["legs"]:
            fine = np.abs(curvature(np.array(leg["control_points"]), t)).max()
            assert fine <= limit * (1 + 1e-6)
            assert leg["max_curvature"] >= fine * (1 - 1e-9)          # the certificate bounds the fine sampling
            assert leg["feasible"] and leg["violations"] == []


def test_routes_join_the_sequence_with_the_right_smoothness(planned):
    scenario, doc, _ = planned
    places = {w.id: complex(*w.at) for w in scenario.waypoints}
    interest = {p.id for p in scenario.interest_points}
    for vsp, epp in zip(doc["vsp"]["gliders"], doc["epp"]["gliders"]):
        glider = scenario.glider(vsp["id"])
        legs = epp["legs"]
        assert [leg["to"] for leg in legs] == vsp["sequence"]
        ends = [complex(*glider.start)] + [places[i] for i in vsp["sequence"][:-1]] + [complex(*glider.goal)]
        for leg, a, b in zip(legs, ends, ends[1:]):
            cp = np.array(leg["control_points"])
            assert abs(complex(*cp[0]) - a) < 1e-6 and abs(complex(*cp[-1]) - b) < 0.01
            assert leg["straight_line_m"] == pytest.approx(abs(b - a))
        _, start_tangent, _ = bezier(np.array(legs[0]["control_points"]), np.array([0.0]))
        heading = compass_to_complex(glider.heading_deg)
        assert abs(cmath.phase(start_tangent[0] / heading)) < 1e-6
        for before, after in zip(legs, legs[1:]):
            if before["to"] not in interest:
                continue
            cb, ca = np.array(before["control_points"]), np.array(after["control_points"])
            _, d_end, _ = bezier(cb, np.array([1.0]))
            _, d_start, _ = bezier(ca, np.array([0.0]))
            assert abs(d_end[0] - d_start[0]) <= 1e-6 * abs(d_end[0])           # hodograph continuity
            jump = abs(curvature(cb, np.array([1.0]))[0] - curvature(ca, np.array([0.0]))[0])
            assert jump <= 1e-3 * doc["epp"]["kappa_max"]                       # curvature continuity


def test_planned_length_is_close_to_but_not_below_straight_line(planned):
    _, doc, png = planned
    for glider in doc["epp"]["gliders"]:
        lengths = [leg["arc_length_m"] for leg in glider["legs"]]
        assert glider["arc_length_m"] == pytest.approx(sum(lengths))
        assert glider["arc_length_m"] >= glider["straight_line_m"]
        assert glider["arc_length_m"] <= 1.10 * glider["straight_line_m"]
    assert png.stat().st_size > 10_000


def test_scenario_2_first_leg_loops_because_of_the_bound(tmp_path):
    out = tmp_path / "plan.json"
    assert main(["plan", str(THESIS / "s2.toml"), "-o", str(out)]) == 0
    first = json.loads(out.read_text())["epp"]["gliders"][0]["legs"][0]
    z = bernstein.evaluate(np.array([complex(*p) for p in first["control_points"]]), np.linspace(0, 1, 4001))
    turning = np.abs(np.diff(np.unwrap(np.angle(np.diff(z))))).sum()
    assert turning > 1.5 * math.pi                     # a loop, not a direct hop to the point 34 m away
    assert first["arc_length_m"] > 3 * first["straight_line_m"]


@pytest.mark.slow
def test_route_that_cannot_meet_the_bound_is_reported_not_hidden():
    # the interest point sits half a metre beside the start, deep inside the 25 m turning circle
    problem = RouteProblem(("g", "ip", "goal"), (0j, 0.5j, 300 + 0.5j), (True,), compass_to_complex(90.0), None,
                           kappa_max(30.0, 12.0))
    route = optimise_route(problem, "g")
    t = np.linspace(0.0, 1.0, 20_001)
    for leg in route.legs:
        fine = np.abs(leg.curve.curvature(t)).max()
        if fine > problem.kappa_max * (1 + 1e-6):
            assert not leg.feasible
            assert any(v.constraint == "curvature" and v.value >= fine * (1 - 1e-9) for v in leg.violations)
    assert not route.feasible


@pytest.mark.slow
def test_infeasible_route_exits_3_and_still_writes_the_plan(tmp_path, capsys):
    # a 1 degree bank limit makes the minimum turn radius 840 m: scenario 3's weaving cannot be flown
    text = (THESIS / "s3.toml").read_text().replace("bank_limit_deg = 30.0", "bank_limit_deg = 1.0")
    scenario = tmp_path / "tight.toml"
    scenario.write_text(text)
    out = tmp_path / "plan.json"
    assert main(["plan", str(scenario), "-o", str(out)]) == 3
    doc = json.loads(out.read_text())
    assert doc["epp"]["feasible"] is False
    bad = [leg for g in doc["epp"]["gliders"] for leg in g["legs"] if not leg["feasible"]]
    assert bad and all(leg["violations"] for leg in bad)
    err = capsys.readouterr().err
    assert "route infeasible" in err and "curvature" in err and "Traceback" not in err


def _turn_aware(path: Path, tmp_path: Path) -> Path:
    text = path.read_text().replace('energy_model = "thesis"', 'energy_model = "turn-aware"', 1)
    out = tmp_path / f"{path.stem}-turn-aware.toml"
    out.write_text(text)
    return out


def _bending(doc: dict) -> float:
    """Integral of kappa^2 ds of a plan's routes, by dense sampling of the control points."""
    t = np.linspace(0.0, 1.0, 20_001)
    total = 0.0
    for glider in doc["epp"]["gliders"]:
        for leg in glider["legs"]:
            cp = np.array(leg["control_points"])
            _, d1, _ = bezier(cp, t)
            total += np.trapezoid(curvature(cp, t) ** 2 * np.abs(d1), t)
    return total


def test_turn_aware_energy_model_trades_length_for_gentler_turns(tmp_path):
    from planner.aircraft import load_polar
    from planner.flight_mechanics import turn_sink_coefficient

    thesis, turning = tmp_path / "thesis.json", tmp_path / "turning.json"
    assert main(["plan", str(THESIS / "s3.toml"), "-o", str(thesis)]) == 0
    assert main(["plan", str(_turn_aware(THESIS / "s3.toml", tmp_path)), "-o", str(turning)]) == 0
    a, b = json.loads(thesis.read_text()), json.loads(turning.read_text())
    assert a["epp"]["energy_model"] == "thesis" and b["epp"]["energy_model"] == "turn-aware"
    assert b["epp"]["feasible"]
    c = turn_sink_coefficient(load_polar("coopsoar-uav"), 12.0)
    length = lambda d: sum(g["arc_length_m"] for g in d["epp"]["gliders"])  # noqa: E731
    assert _bending(b) < _bending(a)                            # gentler turns ...
    assert length(b) >= length(a) - 1e-6                         # ... for a little more length,
    assert length(b) + c * _bending(b) < length(a) + c * _bending(a)     # and less turn-aware cost


def test_bending_gradient_matches_finite_differences():
    from planner.epp import _Program

    problem = RouteProblem(("g", "ip", "t", "goal"), (0j, 800 + 300j, 1500 - 200j, 2500 + 0j), (True, False),
                           compass_to_complex(90.0), None, kappa_max(30.0, 12.0), 96.0)
    program = _Program(problem, 16, 0.01)
    x = program.x0 + 0.01 * np.random.default_rng(0).normal(size=program.layout.n)
    numeric = np.array([(program.objective(x + h) - program.objective(x - h)) / 2e-6
                        for h in np.eye(len(x)) * 1e-6])
    assert np.allclose(program.objective_jac(x), numeric, atol=1e-6)


def test_turn_aware_needs_a_measured_polar(tmp_path, capsys):
    text = _turn_aware(THESIS / "s1.toml", tmp_path).read_text().replace('name = "s1"', 'name = "s1"\naircraft = "SGS"')
    path = tmp_path / "nopolar.toml"
    path.write_text(text)
    assert main(["plan", str(path)]) == 2
    assert "planner.energy_model" in capsys.readouterr().err


def test_a_route_whose_one_programme_stalls_is_certified_split_at_its_thermals():
    """s2 in 3.3 m/s from 152 deg: g1 loops to ip1 (33 m ahead of its start) and leaves t1 where the climb has
    drifted; the whole route as one programme stalls with a cusp after t1, its parts solved apart are certified."""
    import tomllib

    from planner import plan
    from planner.planning import route_problems
    from planner.scenario import parse_scenario

    doc = tomllib.loads((Path(__file__).parent.parent / "runs" / "thesis" / "s2.toml").read_text())
    doc["planner"]["energy_model"] = "physical"
    doc["environment"] = {"wind": {"from_deg": 152.39752163012724, "speed_mps": 3.310810375281767}}
    routes = plan(parse_scenario(doc))
    assert route_problems(routes) == []
    (g1,) = [r for r in routes.routes.gliders if r.id == "g1"]
    assert [leg.end_id for leg in g1.legs] == ["ip1", "t1", "ip2", "goal"]
