"""Errors a user can cause. The CLI prints them as one line and exits non-zero."""


class BedloadError(Exception):
    """Base of every error that is the user's to fix (bad scene, missing engine, ...)."""

    exit_code = 2


class SceneError(BedloadError):
    """A scene key is unknown, of the wrong type, out of range or inconsistent."""


class UnstableError(BedloadError):
    """The time step is past the stability limit (run refused without --force)."""

    exit_code = 1


class BlowUpError(BedloadError):
    """A run diverged; the data written before is kept."""

    exit_code = 3


class EngineError(BedloadError):
    """An external engine is missing, failed, timed out or wrote unreadable output."""

    exit_code = 4


class RunDirError(BedloadError):
    """The run directory is locked, finished, unwritable or not a run."""


class InterruptedRun(BedloadError):
    """Ctrl-C: the run wrote a checkpoint and can be resumed."""

    exit_code = 130


class AnalysisError(BedloadError):
    """A result cannot be analysed as asked (no sheared frames, an empty time window)."""


class ReportError(BedloadError):
    """The report or its campaign cannot be built: no inputs, a bad campaign file, an
    output it cannot write."""
