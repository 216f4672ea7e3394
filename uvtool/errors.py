"""Typed errors with the exit codes the CLI maps them to.

Exit codes (documented in README):
    0  success
    1  processing failed (a solver did not converge, an output could not be written, an internal error)
    2  usage or input error (bad arguments, unreadable file, invalid or unsupported mesh)
"""


class UvtoolError(Exception):
    """Base class: a message meant for the user, and an exit code."""

    exit_code = 1

    def __init__(self, message, path=None):
        super().__init__(message)
        self.message = message
        self.path = None if path is None else str(path)

    def __str__(self):
        return f"{self.path}: {self.message}" if self.path else self.message


class InputError(UvtoolError):
    """The input file or mesh is invalid, unreadable or of an unsupported kind."""

    exit_code = 2


class TopologyError(InputError):
    """The mesh is valid but its topology is not one the requested operation handles."""


class ProcessingError(UvtoolError):
    """The computation failed on a valid input (e.g. a factorization failed)."""

    exit_code = 1


class TexelDensityError(ProcessingError):
    """Charts do not fit the atlas at a fixed texel density.

    Attributes
    ----------
    density : float
        The density asked for, in texels per unit of the charts' lengths.
    largest : float or None
        About the largest density that could fit (the longest chart's side bound, or an
        estimate from the rows needed), in the same units.
    reason : str
        What does not fit, in texels (independent of the length units).
    """

    def __init__(self, message, density, largest, reason, path=None):
        super().__init__(message, path)
        self.density, self.largest, self.reason = float(density), largest, reason


class OutputError(UvtoolError):
    """An output file could not be written (full disk, file size limit, I/O error).

    Output paths that cannot work at all (missing or read-only folder, equal to an input)
    are refused before any work as `InputError`; this is a failure during the writing.
    """

    exit_code = 1
