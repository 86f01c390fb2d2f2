"""coopsoar's simulator: JSBSim flight of a plan through a thermal field — physics and flight only (JSBSim I/O,
trim, inner loops, guidance, thermalling, geodesy, the autopilot, the flight runner; the air it flies through is
the planner's model of it, ``planner.air``). It imports the planner, never the application.

    import planner, sim
    scenario = planner.load_scenario("runs/demo.toml")
    flights = sim.fly_plan(scenario, planner.plan(scenario))    # one sim.GliderFlight per glider
    quick = sim.fly_plan(scenario, planner.plan(scenario), start_airframe=sim.start_point_mass)   # no JSBSim

The entry points are loaded on first use, so that importing a light module of the package (``sim.params``, say,
from ``soar plan``) does not start JSBSim.
"""
from importlib import import_module

_ENTRY_POINTS = {"fly_plan": "sim.flight", "FlightConfig": "sim.flight", "GliderFlight": "sim.flight_log",
                 "start_jsbsim": "sim.airframe", "start_point_mass": "sim.point_mass", "Autopilot": "sim.autopilot"}
__all__ = sorted(_ENTRY_POINTS)


def __getattr__(name: str):
    if name in _ENTRY_POINTS:
        return getattr(import_module(_ENTRY_POINTS[name]), name)
    raise AttributeError(f"module 'sim' has no attribute {name!r}")
