"""Flying plans in real JSBSim: the acceptance checks of the mission runner (no mocks)."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

from planner.ph.quintic import PHQuintic
from planner.routes import GliderRoute, Leg
from sim.geodesy import LocalFrame, least_squares
from sim.route import RouteTracker
from soar.cli import main
from soar.tracks import read_tracks

RUNS = Path(__file__).resolve().parent.parent / "runs"


def fly(tmp_path_factory, scenario: Path, *extra: str) -> tuple[int, dict, Path]:
    out = tmp_path_factory.mktemp(scenario.stem)
    code = main(["fly", str(scenario), "-o", str(out), *extra])
    return code, json.loads((out / "summary.json").read_text()), out


@pytest.fixture(scope="module", params=["s1", "s2", "s3"])
def thesis_flight(request, tmp_path_factory):
    if request.param == "s1":                   # the run's shared reference flight (the same command)
        out = request.getfixturevalue("s1_run")
        return 0, json.loads((out / "summary.json").read_text()), out
    return fly(tmp_path_factory, RUNS / "thesis" / f"{request.param}.toml")


@pytest.mark.flight
def test_every_glider_reaches_goal_and_every_planned_interest_point(thesis_flight):
    code, summary, out = thesis_flight
    assert code == 0
    plan = json.loads((out / "plan.json").read_text())
    for glider, vsp in zip(summary["gliders"], plan["vsp"]["gliders"]):
        assert glider["outcome"] == "goal"
        planned = [i for i in vsp["sequence"] if i.startswith("ip")]
        assert glider["interest_points_reached"] == planned and glider["interest_points_missed"] == []
        assert all(d <= 10.0 for d in glider["interest_point_closest_m"].values())


@pytest.mark.flight
def test_tracking_airspeed_and_coordination_meet_the_acceptance_limits(thesis_flight):
    _, summary, out = thesis_flight
    tracks = read_tracks(out / "tracks.npz")
    for glider in summary["gliders"]:
        assert glider["cross_track_rms_m"] < 5.0 and glider["cross_track_max_m"] < 20.0
        assert glider["airspeed_error_max_mps"] < 1.0
        assert glider["sideslip_max_deg"] < 3.0
        track = tracks[glider["id"]]
        cruise = track["mode"] == 0
        assert np.sqrt(np.mean(track["cross_track_m"][cruise] ** 2)) == pytest.approx(glider["cross_track_rms_m"])
        assert len(track["t"]) == pytest.approx(glider["sim_time_s"] * 10.0, abs=2)     # logged at 10 Hz


@pytest.mark.flight
def test_thermals_are_climbed_and_left(thesis_flight):
    _, summary, _ = thesis_flight
    for glider in summary["gliders"]:
        for thermal in glider["thermals"]:
            assert thermal["achieved_gain_m"] >= thermal["planned_gain_m"]
            assert thermal["left_because"] == "gain"


#: the reference flights of s1-s3: (final height m, cross-track RMS m, largest airspeed error m/s) per glider, taken
#: when JSBSim took over the guidance law and the navigation went to 10 Hz ticks, the arrival measured on the
#: capture circle. These tolerances (a few cm, a few mm/s: floating-point noise grown over a flight, and
#: no more) are what any change meant to leave the flight alone is held to; a change meant to alter the flight
#: takes the numbers again and says why.
REFERENCE_FLIGHT = {
    "s1": {"g1": (138.12239049808966, 0.4256416546738117, 0.22630039219779086),
           "g2": (134.31717256276835, 0.4577467521748008, 0.38154077292796806)},
    "s2": {"g1": (140.29285908074712, 0.5080422206761791, 0.4450820306995169),
           "g2": (134.31717256276835, 0.4577467521748008, 0.38154077292796806)},
    "s3": {"g1": (160.5827498134075, 0.30916933289476883, 0.2183980725334802),
           "g2": (123.58307548968743, 0.39188142378235513, 0.22273674701692237)},
}
HEIGHT_TOLERANCE_M, CROSS_TRACK_TOLERANCE_M, AIRSPEED_TOLERANCE_MPS = 0.05, 0.01, 0.005

#: the same flights with the inner loops and the guidance law in Python (the loops before every 120 Hz step,
#: guidance at 60 Hz, the field set at every step), and how far moving them into JSBSim may take them: measured, at
#: goal within 0.38 m, cross-track RMS within 0.03 m, the largest airspeed error within 0.047 m/s (s1's g2: 0.38
#: where it was 0.43).
IN_PYTHON = {
    "s1": {"g1": (137.92941632137237, 0.4228157912208088, 0.21766353552539464),
           "g2": (134.696797372376, 0.43542158522037994, 0.4287951120256004)},
    "s2": {"g1": (140.17059987313516, 0.5049952128476211, 0.4325705987543067),
           "g2": (134.696797372376, 0.43542158522037994, 0.4287951120256004)},
    "s3": {"g1": (160.325930267823, 0.3349797998961813, 0.21522783742609874),
           "g2": (123.37891407318092, 0.4047117704802422, 0.218435401081571)},
}
IN_PYTHON_TOLERANCES = (1.0, 0.1, 0.05)


@pytest.mark.parametrize("reference, tolerances", [
    (REFERENCE_FLIGHT, (HEIGHT_TOLERANCE_M, CROSS_TRACK_TOLERANCE_M, AIRSPEED_TOLERANCE_MPS)),
    (IN_PYTHON, IN_PYTHON_TOLERANCES)], ids=["today", "guidance-in-python"])
@pytest.mark.flight
def test_the_flight_is_the_references_within_the_stated_tolerances(thesis_flight, reference, tolerances):
    _, summary, _ = thesis_flight
    before = reference[summary["scenario"]]
    for glider in summary["gliders"]:
        for value, expected, tolerance in zip((glider["final_height_m"], glider["cross_track_rms_m"],
                                               glider["airspeed_error_max_mps"]), before[glider["id"]], tolerances):
            assert value == pytest.approx(expected, abs=tolerance)


@pytest.mark.flight
def test_allen_thermal_of_w_star_2_5_gives_the_planned_gain(tmp_path_factory):
    code, summary, _ = fly(tmp_path_factory, RUNS / "checks" / "one_thermal.toml")
    glider = summary["gliders"][0]
    assert code == 0 and glider["outcome"] == "goal"
    (thermal,) = glider["thermals"]
    assert thermal["id"] == "t1" and thermal["left_because"] == "gain"
    # the plan's gain is the climb at the pass of the next leg's course nearest the 150 m wanted (a circle climbs
    # ~25 m here), and the flight leaves there
    assert abs(thermal["planned_gain_m"] - 150.0) <= 13.0
    assert thermal["achieved_gain_m"] == pytest.approx(thermal["planned_gain_m"], abs=3.0)
    assert thermal["climb_mps"] > 0.8


@pytest.mark.flight
def test_short_of_energy_lands_out_and_says_where_and_why(tmp_path_factory):
    code, summary, out = fly(tmp_path_factory, RUNS / "checks" / "short_of_energy.toml")
    glider = summary["gliders"][0]
    assert code == 4 and glider["outcome"] == "landed_out"
    assert glider["final_height_m"] < 2.0
    detail = glider["outcome_detail"]
    assert "landed out at" in detail and "from the goal" in detail and "1:40.0" in detail
    assert (out / "plan.json").exists() and (out / "tracks.npz").exists()


@pytest.mark.flight
def test_the_arrival_is_measured_on_the_capture_circle(s1_run):
    """s1's g1 crosses the goal's circle between two ticks: its arrival height lies between their heights (the
    records at 10 Hz are the ticks)."""
    summary = json.loads((s1_run / "summary.json").read_text())
    track, glider = read_tracks(s1_run / "tracks.npz")["g1"], summary["gliders"][0]
    heights = track["height_m"][-2:]
    assert min(heights) - 1e-9 <= glider["final_height_m"] <= max(heights) + 1e-9


@pytest.mark.flight
def test_same_scenario_and_seed_fly_identically(tmp_path_factory):
    runs = [fly(tmp_path_factory, RUNS / "checks" / "one_thermal.toml", "--seed", "7") for _ in range(2)]
    strip = lambda s: {**s, "gliders": [{k: v for k, v in g.items() if k != "wall_time_s"}  # noqa: E731
                                        for g in s["gliders"]]}
    assert strip(runs[0][1]) == strip(runs[1][1]) and runs[0][1]["seed"] == 7
    first, second = (read_tracks(out / "tracks.npz") for _, _, out in runs)
    for glider in first:
        for name in first[glider]:
            assert np.array_equal(first[glider][name], second[glider][name], equal_nan=True)


@pytest.mark.flight
def test_sgs126_follows_its_route(tmp_path_factory):
    code, summary, _ = fly(tmp_path_factory, RUNS / "checks" / "sgs126.toml")
    glider = summary["gliders"][0]
    assert code == 0 and summary["aircraft"] == "sgs126"
    assert glider["cross_track_rms_m"] < 5.0 and glider["cross_track_max_m"] < 20.0
    assert glider["interest_points_missed"] == []


@pytest.mark.flight
def test_fly_takes_a_given_plan_and_rejects_unknown_ids(tmp_path):
    scenario = RUNS / "checks" / "one_thermal.toml"
    plan = tmp_path / "plan.json"
    assert main(["plan", str(scenario), "-o", str(plan)]) == 0
    assert main(["fly", str(scenario), "--plan", str(plan), "-o", str(tmp_path / "run")]) == 0
    doc = json.loads(plan.read_text())
    doc["vsp"]["gliders"][0]["sequence"][0] = "nowhere"
    plan.write_text(json.dumps(doc))
    assert main(["fly", str(scenario), "--plan", str(plan), "-o", str(tmp_path / "bad")]) == 2


def test_fast_local_frame_matches_pymap3d():
    frame = LocalFrame(36.62, -116.02)
    rng = np.random.default_rng(0)
    for x, y in rng.uniform(-10_000.0, 10_000.0, (300, 2)):
        lat, lon, _ = frame.to_geodetic(x, y, 0.0)
        fx, fy = frame.to_local(lat, lon)
        assert math.hypot(fx - x, fy - y) < 0.05


def test_the_frames_least_squares_is_lapacks_without_lapack():
    rng = np.random.default_rng(3)
    scales = np.array([1.0, 3.0, 1e-2, 5e-2, 1e-3, 1e-4, 2e-4, 3e-4, 1e-5])      # columns as unlike as the frame's
    rows = rng.uniform(-1.0, 1.0, (441, 9)) * scales
    truth = rng.normal(size=9) / scales
    targets = rows @ truth + rng.normal(scale=1e-3, size=441)
    (fitted,) = least_squares(list(rows.T), [targets])
    reference = np.linalg.lstsq(rows, targets, rcond=None)[0]
    assert np.allclose(fitted, reference, rtol=1e-8, atol=0.0)


def test_route_projection_finds_the_nearest_point():
    curve = PHQuintic(0j, 10 + 2j, 6 - 3j, 9 + 4j)
    route = RouteTracker(GliderRoute("g", (Leg("a", "b", curve, 0.0, 0.0),), 0, ""))
    rng = np.random.default_rng(1)
    dense = np.linspace(0.0, 1.0, 20001)
    points = curve.point(dense)
    t = 0.0
    for u in np.sort(rng.uniform(0.0, 1.0, 40)):
        p = complex(curve.point(u)[0]) + complex(*rng.normal(0.0, 2.0, 2))
        proj = route.project(p, 0, t)
        t = proj.t
        assert abs(p - proj.point) <= np.abs(points - p).min() + 1e-6
        assert proj.s == pytest.approx(float(curve.arc_length_at(proj.t)[0]))
        assert abs(proj.cross_track) == pytest.approx(abs(p - proj.point), abs=1e-6) or proj.t in (0.0, 1.0)


@pytest.mark.flight
def test_turn_aware_model_is_within_3_percent_of_the_flight(thesis_flight):
    _, summary, _ = thesis_flight
    for glider in summary["gliders"]:
        flown = glider["air_relative_cruise_loss_m"]
        assert glider["predicted_cruise_loss_turn_aware_m"] == pytest.approx(flown, rel=0.03)
        # the thesis model (glide ratio 20 where the aircraft flies ~21.8) is visibly further off
        thesis_error = abs(glider["predicted_cruise_loss_thesis_m"] / flown - 1)
        assert thesis_error > 2 * abs(glider["predicted_cruise_loss_turn_aware_m"] / flown - 1)
        assert glider["predicted_height_loss_turn_aware_m"] == pytest.approx(
            glider["predicted_cruise_loss_turn_aware_m"] - sum(t["planned_gain_m"] for t in glider["thermals"]))
