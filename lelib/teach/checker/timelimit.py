"""Time limits for sympy work inside a check (SIGALRM; nests)."""
from __future__ import annotations

import signal
import threading
import time
from contextlib import contextmanager

__all__ = ["Timeout", "time_limit"]


class Timeout(BaseException):
    """Raised by the alarm; a BaseException so that sympy's ``except Exception`` can't eat it."""


@contextmanager
def time_limit(seconds):
    """Interrupt the body after ``seconds`` (main thread, POSIX); elsewhere no limit.

    Nests: an enclosing limit keeps running and fires no later than it would have.
    """
    usable = (seconds and seconds > 0 and hasattr(signal, "setitimer")
              and threading.current_thread() is threading.main_thread())
    if not usable:
        yield
        return
    def _raise(signum, frame):
        raise Timeout()

    start = time.monotonic()
    old_handler = signal.signal(signal.SIGALRM, _raise)
    outer = signal.getitimer(signal.ITIMER_REAL)[0]
    signal.setitimer(signal.ITIMER_REAL, min(seconds, outer) if outer > 0 else seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old_handler)
        if outer > 0:                      # re-arm the enclosing limit with what is left of it
            left = outer - (time.monotonic() - start)
            signal.setitimer(signal.ITIMER_REAL, max(left, 1e-3))
