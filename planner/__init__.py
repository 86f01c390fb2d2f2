"""coopsoar's planner: the scenario model and reader, visitation sequence planning (VSP), PH-quintic routes
(EPP), the typed plan, and the models the plan is made with (the air, the aircraft's polar, the energy models).
It never imports the simulator.

    import planner
    scenario = planner.load_scenario("runs/demo.toml")
    result = planner.plan(scenario)                 # a planner.Plan: .visits and .routes
    planner.write_plan(result, "plan.json")

This module is the planner's API: the simulator (``sim``) and the application (``soar``) import the planner
through it and through the subpackages in ``PUBLIC_SUBPACKAGES`` only (a test holds it). The numba kernel of
the ``lns`` solver is compiled on its first use, not on import.
"""
from planner.air import ThermalField, allen_profile, column_centre, column_foot, point_updraft
from planner.aircraft import AircraftError, PolarError, aircraft_folder, load_polar, polar_file
from planner.conversions import compass_deg, compass_to_complex, height_of_range, range_of_height, wind_vector
from planner.energy import PlanEnergyModel, TurnAwareModel, planned_gain, start_height_m
from planner.flight_mechanics import DEFAULT_BANK_LIMIT_DEG, G, circling_radius, kappa_max, thermalling_radius
from planner.glide import GlidePolar
from planner.ph.quintic import PHQuintic
from planner.planning import InfeasibleScenario, plan, require_flyable, route_problems, summary_lines
from planner.plans import (
    GliderVisits,
    Plan,
    Visits,
    finite_or_null,
    plan_from_dict,
    plan_json,
    plan_to_dict,
    read_plan,
    write_plan,
)
from planner.prediction import height_profile, predicted_arrival_height
from planner.risk import Fallback, GliderRisk, PlanRisk, fallbacks, final_glide_height, goal_probability
from planner.routes import GliderRoute, Leg, LegPrediction, RoutePlan, RoutePrediction, ThermalPrediction
from planner.scenario import (
    COORDINATE_RANGE_M,
    ENERGY_MODELS,
    FORECAST_DEFAULTS,
    NAME_PATTERN,
    NAME_RULE,
    THERMAL_DEFAULTS,
    Glider,
    InterestPoint,
    LandingField,
    Scenario,
    ScenarioError,
    Table,
    Thermal,
    load_scenario,
    parse_scenario,
    read_document,
)
from planner.top import TopFormatError, TopInstance, read_best_known, read_top, scenario_document

#: the subpackages whose own API is public too: the PH curves' Bernstein arithmetic and the VSP solvers
PUBLIC_SUBPACKAGES = ("planner.ph", "planner.vsp")

__all__ = [
    "COORDINATE_RANGE_M", "DEFAULT_BANK_LIMIT_DEG", "ENERGY_MODELS", "FORECAST_DEFAULTS", "G", "NAME_PATTERN",
    "NAME_RULE", "PUBLIC_SUBPACKAGES", "THERMAL_DEFAULTS", "AircraftError", "Glider", "GlidePolar", "GliderRoute",
    "GliderVisits", "InfeasibleScenario", "InterestPoint", "LandingField", "Leg", "LegPrediction", "PHQuintic",
    "Plan", "PlanEnergyModel", "PolarError", "RoutePlan", "RoutePrediction", "Scenario", "ScenarioError", "Table",
    "Thermal", "ThermalField", "ThermalPrediction", "TopFormatError", "TopInstance", "TurnAwareModel", "Visits",
    "aircraft_folder", "allen_profile", "circling_radius", "column_centre", "column_foot", "compass_deg",
    "compass_to_complex", "finite_or_null", "height_of_range", "height_profile", "kappa_max", "load_polar",
    "load_scenario", "parse_scenario", "plan", "plan_from_dict", "plan_json", "plan_to_dict", "planned_gain",
    "point_updraft", "polar_file", "predicted_arrival_height", "range_of_height", "read_best_known", "read_document",
    "read_plan", "read_top", "require_flyable", "route_problems", "scenario_document", "start_height_m",
    "summary_lines", "thermalling_radius", "wind_vector", "write_plan",
]
__all__ += ["Fallback", "GliderRisk", "PlanRisk", "fallbacks", "final_glide_height", "goal_probability"]  # planner.risk
