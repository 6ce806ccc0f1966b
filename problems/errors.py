"""Typed errors for bad input. Each names the file, the field path and what was expected."""

from __future__ import annotations


class ProblemError(Exception):
    """Bad input in a problem file (or a file it refers to).

    ``file``: the path, ``field``: a dotted path such as ``ik.target.position`` or
    ``planners[1].id``, ``expected``: what would have been accepted, ``got``: what was found.
    ``str(err)`` is one line: ``FILE: FIELD: MESSAGE (expected …, got …)``.
    """

    def __init__(self, message: str, *, file: str | None = None, field: str | None = None,
                 expected: str | None = None, got: object = None) -> None:
        super().__init__(message)
        self.message = message
        self.file = file
        self.field = field
        self.expected = expected
        self.got = got

    def with_file(self, file: str) -> ProblemError:
        if self.file is None:
            self.file = str(file)
        return self

    def __str__(self) -> str:
        parts = [p for p in (self.file, self.field) if p]
        text = self.message
        extra = []
        if self.expected is not None:
            extra.append(f"expected {self.expected}")
        if self.got is not None:
            got = repr(self.got)
            extra.append(f"got {got if len(got) <= 80 else got[:77] + '...'}")
        if extra:
            text += " (" + ", ".join(extra) + ")"
        return ": ".join(parts + [text])


class ProblemFileNotFoundError(ProblemError):
    """The problem file (or a file it names) does not exist."""


class ProblemSyntaxError(ProblemError):
    """The file is not valid YAML."""


class ProblemValidationError(ProblemError):
    """A field has the wrong type, shape, value, or is unknown."""


class UnknownRobotError(ProblemValidationError):
    """The robot name is not in the catalog; the message lists the known names."""


class UnknownPlannerIdError(ProblemValidationError):
    """A planner id is not registered (or does not accept the problem's kind)."""
