"""Aircraft data shipped with coopsoar: one folder per aircraft holding its measured polar (``polar.toml``),
its autopilot parameters (``params.toml``) and, for our own models, the JSBSim model (``NAME.xml``).
Read through :func:`planner.aircraft.aircraft_folder`; this package has no code."""
