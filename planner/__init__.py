"""coopsoar's planner: the scenario model and reader, visitation sequence planning (VSP), PH-quintic routes
(EPP) and the typed plan. numpy and scipy only — planning never imports the simulator.

    import planner
    scenario = planner.load_scenario("runs/demo.toml")
    result = planner.plan(scenario)                 # a planner.Plan: .visits and .routes
    planner.write_plan(result, "plan.json")
"""
from planner.planning import InfeasibleScenario, plan, route_problems
from planner.plans import GliderVisits, Plan, Visits, read_plan, write_plan
from planner.routes import GliderRoute, Leg, RoutePlan
from planner.scenario import Scenario, ScenarioError, load_scenario

__all__ = ["GliderRoute", "GliderVisits", "InfeasibleScenario", "Leg", "Plan", "RoutePlan", "Scenario",
           "ScenarioError", "Visits", "load_scenario", "plan", "read_plan", "route_problems", "write_plan"]
