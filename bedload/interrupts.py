"""SIGTERM (a batch scheduler's notice, `kill`) taken as Ctrl-C by a command that runs
many runs (a sweep, a cross-check), so that it stops them as it stops on Ctrl-C: their
engines ended, their run directories marked, exit code 130."""

from __future__ import annotations

import signal
import threading


class TermAsInterrupt:
    """Within it, SIGTERM raises KeyboardInterrupt in the main thread (elsewhere it does
    nothing: only the main thread may set a signal handler)."""

    def __enter__(self):
        self._previous = None
        if threading.current_thread() is threading.main_thread():
            self._previous = signal.signal(signal.SIGTERM, self._raise)
        return self

    @staticmethod
    def _raise(signum, frame):
        raise KeyboardInterrupt

    def __exit__(self, *exc):
        if self._previous is not None:
            signal.signal(signal.SIGTERM, self._previous)
        return False
