"""Is a Rerun viewer there to stream to? Asked before a flight streams to one, because Rerun's gRPC sink never
says: to a closed port it retries for minutes and its flush then fails; to a port that accepts but does not
answer, its disconnect (and so the interpreter's exit) waits for ever. A viewer that does not answer here is left
out with a one-line warning, and the flight records to flight.rrd alone."""
from __future__ import annotations

import os
import socket
import sys
from urllib.parse import urlsplit

PROBE_S = 2.0
#: The HTTP/2 client preface and an empty SETTINGS frame: a gRPC server (the viewer's) answers with its SETTINGS.
HTTP2_HELLO = b"PRI * HTTP/2.0\r\n\r\nSM\r\n\r\n" + b"\x00\x00\x00\x04\x00\x00\x00\x00\x00"
SETTINGS_FRAME = 0x04


def unanswered(url: str, timeout_s: float = PROBE_S) -> str | None:
    """Why the gRPC server at ``url`` (rerun+http://HOST:PORT/proxy) cannot be streamed to, or None when it
    answers HTTP/2 within ``timeout_s``."""
    parts = urlsplit(url)
    where = f"{parts.hostname}:{parts.port}"
    try:
        connection = socket.create_connection((parts.hostname, parts.port), timeout=timeout_s)
    except OSError as exc:
        return f"{where} cannot be reached ({exc.strerror or exc})"
    with connection:
        try:
            connection.sendall(HTTP2_HELLO)
            header = connection.recv(9)
        except OSError:
            header = b""
    if len(header) < 4 or header[3] != SETTINGS_FRAME:
        return f"{where} does not answer as a Rerun viewer (gRPC) within {timeout_s:g} s"
    return None


def no_display() -> str | None:
    """Why a viewer window cannot open here (None when it may): on Linux, no X11 or Wayland display."""
    if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
                                                  or os.environ.get("WAYLAND_SOCKET")):
        return "no display to open a viewer on (DISPLAY and WAYLAND_DISPLAY are unset)"
    return None
