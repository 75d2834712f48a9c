"""Errors that the command line reports as a clear message with exit status 2."""
from __future__ import annotations


class InputError(Exception):
    """Bad user input: names the file, the key (and line when known) and what was expected."""

    def __init__(self, file: str | None, key: str | None, expected: str, line: int | None = None):
        key, expected = (None if key is None else " ".join(str(key).split())), " ".join(expected.split())  # one line
        self.file, self.key, self.expected, self.line = file, key, expected, line
        where = file or "<input>"
        if line is not None:
            where += f":{line}"
        super().__init__(f"{where}: {key}: {expected}" if key else f"{where}: {expected}")


class MechanismError(Exception):
    """A well-formed mechanism that cannot be analysed (loops do not close, motion undetermined)."""


class NonFiniteW(MechanismError):
    """W is not finite at a re-drawn geometry (an expression of the file is infinite or undefined
    there): more samples would not change it."""


class LoopsUnreachable(MechanismError):
    """The closed loops cannot be followed to an actuated position (a singularity on the way,
    or a position they cannot reach): `position`, as a list."""

    def __init__(self, message: str, position: list[float] | None = None):
        super().__init__(message)
        self.position = position
