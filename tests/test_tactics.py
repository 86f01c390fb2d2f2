"""The tactics' rules (sim.tactics) on hand-made states: final glides in still air and wind, the best safe landing
in reach, the search floor with and without one, going home, and the choice of a field to land out at. No flight:
each rule is given a position, a height and a wind."""
from __future__ import annotations

import math

import pytest

from planner import GlidePolar, load_polar
from planner.scenario import Thermal
from sim.replanning import BELIEVED, DOUBT_TIME_S, Observation, ThermalMap
from sim.tactics import SafeLanding, Tactics, field_at

POLAR = GlidePolar(load_polar("coopsoar-uav"))
RESERVE = 30.0
GOAL = SafeLanding("goal", 5000 + 0j, 30.0, is_goal=True)
NEAR_FIELD = SafeLanding("near", 1000 + 0j, 100.0)
FAR_FIELD = SafeLanding("far", -3000 + 0j, 100.0)


def tactics(*fields: SafeLanding) -> Tactics:
    return Tactics(POLAR, RESERVE, GOAL, fields)


def still_air_height(distance: float) -> float:
    """A glide at the polar's best-glide speed: distance times sink over speed."""
    speed = POLAR.speed_to_fly(0.0)
    return distance * float(POLAR.sink(speed, 0.0)) / speed


def test_a_final_glide_in_still_air_is_the_distance_over_the_best_glide_ratio():
    assert tactics().needed_m(0j, GOAL.at, 0j) == pytest.approx(still_air_height(5000.0), rel=1e-12)
    assert tactics().needed_m(GOAL.at, GOAL.at, 0j) == 0.0


def test_a_headwind_needs_more_height_a_tailwind_less_and_a_wind_that_beats_the_glider_is_out_of_reach():
    t = tactics()
    still = t.needed_m(0j, GOAL.at, 0j)
    assert t.needed_m(0j, GOAL.at, complex(-4.0, 0.0)) > 1.3 * still          # from the goal: a headwind
    assert t.needed_m(0j, GOAL.at, complex(4.0, 0.0)) < 0.8 * still
    assert t.needed_m(0j, GOAL.at, complex(0.0, 4.0)) > still                 # a crosswind costs a little
    assert math.isinf(t.needed_m(0j, GOAL.at, complex(-40.0, 0.0)))


def test_the_best_fallback_is_the_landing_with_most_height_to_spare():
    t = tactics(NEAR_FIELD, FAR_FIELD)
    low = RESERVE + still_air_height(1000.0) + 5.0                          # the near field only, just
    best = t.best_fallback(0j, low, 0j)
    assert best.landing is NEAR_FIELD and best.margin_m == pytest.approx(5.0)
    assert t.best_fallback(0j, RESERVE + still_air_height(1000.0) - 1.0, 0j) is None
    high = RESERVE + still_air_height(5000.0) + 1.0                         # every landing in reach
    assert t.best_fallback(0j, high, 0j).landing is NEAR_FIELD               # the one with most to spare


def test_a_search_goes_down_to_where_the_best_landing_stops_being_in_reach_or_to_the_reserve_without_one():
    t = tactics(NEAR_FIELD)
    near = still_air_height(1000.0)
    assert t.search_floor(0j, RESERVE + near + 50.0, 0j) == pytest.approx(RESERVE + near)
    assert t.search_floor(0j, RESERVE + near - 1.0, 0j) == RESERVE              # nothing in reach: the reserve
    assert tactics().search_floor(0j, 100.0, 0j) == RESERVE                   # the goal far out of reach


def test_the_goal_is_in_reach_with_the_reserve_or_only_above_the_ground():
    t, needed = tactics(), still_air_height(5000.0)
    assert t.goal_in_reach(0j, needed + RESERVE, 0j)
    assert not t.goal_in_reach(0j, needed + RESERVE - 1.0, 0j)
    assert t.goal_in_reach(0j, needed + 1.0, 0j, with_reserve=False)
    assert not t.goal_in_reach(0j, needed - 1.0, 0j, with_reserve=False)


def test_a_glider_lands_out_only_when_neither_the_goal_nor_a_thermal_ahead_is_in_reach():
    t = tactics(NEAR_FIELD, FAR_FIELD)
    low = still_air_height(1000.0) + 10.0
    assert t.outlanding(0j, low, 0j, []) is NEAR_FIELD
    assert t.outlanding(0j, low, 0j, [complex(800.0, 0.0)]) is None          # a thermal ahead in reach: go on
    assert t.outlanding(0j, still_air_height(5000.0) + 1.0, 0j, []) is None  # the goal in reach: go home
    assert t.outlanding(0j, still_air_height(1000.0) - 1.0, 0j, []) is None  # no field in reach either
    assert tactics().outlanding(0j, low, 0j, []) is None                      # no fields at all
    # in a strong easterly a field 1.5 km downwind is in reach where the one 1 km upwind is not
    downwind = SafeLanding("downwind", -1500 + 0j, 100.0)
    wind = complex(-8.0, 0.0)
    assert tactics(NEAR_FIELD, downwind).outlanding(0j, still_air_height(1000.0) + 10.0, wind, []) is downwind


def test_the_field_a_glider_is_over_is_the_nearest_whose_circle_holds_it():
    assert field_at((NEAR_FIELD, FAR_FIELD), complex(1050.0, 0.0)) is NEAR_FIELD
    assert field_at((NEAR_FIELD, FAR_FIELD), complex(1200.0, 0.0)) is None
    assert tactics().over(GOAL, complex(5020.0, 0.0)) and not tactics().over(GOAL, complex(5040.0, 0.0))


def test_a_thermal_searched_in_vain_is_believed_less_and_then_not_planned():
    """The prior's odds halve for every DOUBT_TIME_S of a teammate's vain search; found is 1, not found 0."""
    forecast = (Thermal("t1", (0.0, 0.0), 0.0, 100.0), Thermal("t2", (500.0, 0.0), 0.0, 100.0))
    team = ThermalMap(forecast)
    assert team.belief("t1", 10.0) == 1.0
    assert not team.searched("t1", DOUBT_TIME_S * 0.5, 10.0)
    assert team.belief("t1", 10.0) == pytest.approx(0.5 ** 0.5)
    assert team.searched("t1", DOUBT_TIME_S * 1.5, 40.0)                       # below BELIEVED now: replan
    assert team.belief("t1", 40.0) < BELIEVED and {t.id for t in team.thermals(40.0, 150.0)} == {"t2"}
    assert team.belief("t1", 45.0) == 1.0                                      # the search is over: the prior
    team.observe(Observation("t2", 50.0, "g1", True, (510.0, 0.0), 2.0))
    team.observe(Observation("t1", 50.0, "g2", False))
    assert team.belief("t2", 60.0) == 1.0 and team.belief("t1", 60.0) == 0.0
