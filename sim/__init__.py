"""coopsoar's simulator: JSBSim flight of a plan through a thermal field — physics and flight only (JSBSim I/O,
trim, inner loops, guidance, thermalling, the thermal field, geodesy, the flight runner). It imports the planner,
never the application.

    import planner, sim
    scenario = planner.load_scenario("runs/demo.toml")
    flights = sim.fly_plan(scenario, planner.plan(scenario))    # one sim.GliderFlight per glider
"""
from sim.flight import FlightConfig, GliderFlight, fly_plan
from sim.thermals import ThermalField

__all__ = ["FlightConfig", "GliderFlight", "ThermalField", "fly_plan"]
