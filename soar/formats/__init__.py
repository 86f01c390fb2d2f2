"""File formats of the soaring and UAV tools: IGC flights, SeeYou CUP waypoints, MAVLink missions, a Foxglove layout.

Each module is a small library over the field's own reader/writer (aerofiles, pymavlink), so that what we write is
what those tools read; the command line and the flight pipeline call these functions.
"""
