"""Telemetry of flights: MCAP logs (``mcap_log``) and Rerun recordings (``rerun_log``), both fed by the mission
runner at the logging rate through the same two calls, ``record(glider, row)`` and ``event(glider, event)``,
and closed in every path (``close``)."""
