"""Every error the tool raises on bad input, in one hierarchy (the command line exits 2 on any)."""

from __future__ import annotations

__all__ = [
    "TendonError",
    "GripperError",
    "SpecError",
    "StudyError",
    "UncertaintyError",
    "ResultsError",
    "NoFeasibleRun",
    "PartDamaged",
    "ForeignPart",
    "CommandError",
]


class TendonError(ValueError):
    """Input the tool cannot use: a file, a key in it, an argument or stored results.

    ``str(error)`` is the one line the command line prints. ``where`` (a file, a table or an
    argument), ``key`` (the key path inside it) and ``reason`` (what was expected) carry the
    same message in parts when the raiser knows them, so callers re-word or re-locate an error
    from its parts instead of cutting its text. A subclass of ValueError: callers written
    against the old per-module classes catch ValueError.
    """

    def __init__(self, message: str = "", *, where: str | None = None, key: str | None = None, reason=None):
        if not message:
            message = ": ".join(p for p in (where, f"`{key}`" if key else None, reason) if p)
        super().__init__(message)
        self.where = where
        self.key = key
        self.reason = reason

    def __reduce__(self):
        # Keep the parts when an error crosses a process boundary (loky, Dask).
        return _rebuild, (type(self), str(self), self.where, self.key, self.reason)


def _rebuild(cls, message, where, key, reason):
    return cls(message, where=where, key=key, reason=reason)


class GripperError(TendonError):
    """A gripper description that cannot be used; the message names the source and every key path."""


class SpecError(TendonError):
    """A file read by the tool (study, analysis, design table) that cannot be used."""


class StudyError(SpecError):
    """A study file that cannot be used; the message names the file and the key."""


class UncertaintyError(SpecError):
    """An uncertain parameter or an analysis setting that cannot be used; the message names it."""


class ResultsError(TendonError):
    """Stored results are missing or do not follow the schema."""


class NoFeasibleRun(ResultsError):
    """A best run was asked for, and no finished run satisfies its constraints: the command line
    exits with ``exit_status`` 3, as ``tendon study run`` does for such a study."""

    exit_status = 3


class PartDamaged(StudyError):
    """A part file's bytes are not vouched for by its checksum file: its task must run again."""


class ForeignPart(StudyError):
    """A part file of another study, or of another version of the study file."""


class CommandError(TendonError):
    """Bad input on the command line: printed as one line, exit status 2."""
