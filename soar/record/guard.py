"""What the recorders share in how they end: Ctrl-C and SIGTERM held back while a file is finished, and the
one-line warning a recorder gives when the run goes on without part of it."""
from __future__ import annotations

import signal
import sys
import threading
from contextlib import contextmanager

DEFERRED_SIGNALS = {signal.SIGINT, signal.SIGTERM}


@contextmanager
def signals_deferred():
    """Hold Ctrl-C and SIGTERM back while a file is being finished (its footer written): they are delivered,
    and acted on, right after. Nests; a no-op off the main thread."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, DEFERRED_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


def warn(text: str) -> None:
    """A recorder's one-line warning on stderr: the run goes on."""
    print(f"warning: {text}", file=sys.stderr, flush=True)
