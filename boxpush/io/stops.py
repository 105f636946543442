"""Stop signals (SIGINT, SIGTERM) held off while files are written: `stops_held` and the
`defer_stop` its cooperating handlers ask (`boxpush.cli.support`)."""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator

_held = 0
"""How many `stops_held` blocks the main thread is inside."""
_deferred: list[int] = []
"""Stop signals that arrived inside them, for their end (`defer_stop`)."""


@contextlib.contextmanager
def stops_held() -> Iterator[None]:
    """SIGINT and SIGTERM wait for the end of the block, so a file being written or a group of
    renames is never cut in half by a stop.

    The signals are blocked in this thread, and the handlers of the command line ask
    `defer_stop` first: a signal the kernel gives to another thread still runs its Python
    handler in the main thread, in the middle of the block. At the end of the outermost
    block a deferred signal is raised again, for whichever handler is then installed."""
    main = threading.current_thread() is threading.main_thread()
    stops = {signal.SIGINT, signal.SIGTERM}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, stops)
    global _held
    _held += main
    try:
        yield
    finally:
        _held -= main
        signal.pthread_sigmask(signal.SIG_SETMASK, old)
        if main and not _held and _deferred:
            signum = _deferred[0]
            _deferred.clear()
            signal.raise_signal(signum)


def defer_stop(signum: int) -> bool:
    """For a stop signal's handler: inside `stops_held`, keep `signum` for the block's end and
    return True (the handler then does nothing); outside, False."""
    if _held:
        _deferred.append(signum)
        return True
    return False
