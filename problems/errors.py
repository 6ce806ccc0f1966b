"""Typed errors for bad input. Each names the file, the field path and what was expected."""

from __future__ import annotations

import re
import reprlib

# a bounded repr: cuts strings, lists, mappings and nesting *before* building the text, so a
# value from a YAML alias bomb (a shared structure of 10⁹ leaves) costs microseconds to show
_SHORT = reprlib.Repr()  # Python 3.11's Repr takes no keyword arguments
_SHORT.maxlevel, _SHORT.maxdict, _SHORT.maxlist, _SHORT.maxtuple, _SHORT.maxset = 3, 6, 8, 8, 6
_SHORT.maxstring, _SHORT.maxother, _SHORT.maxlong = 70, 70, 40
MAX_GOT_CHARS = 80


def short_repr(value: object) -> str:
    """``repr(value)`` in at most ``MAX_GOT_CHARS`` characters, built without formatting the whole value."""
    text = _SHORT.repr(value)
    return text if len(text) <= MAX_GOT_CHARS else text[: MAX_GOT_CHARS - 3] + "..."


class ProblemError(Exception):
    """Bad input in a problem file (or a file it refers to).

    ``file``: the path, ``field``: a dotted path such as ``ik.target.position`` or
    ``planners[1].id``, ``expected``: what would have been accepted, ``got``: what was found.
    ``str(err)`` is one line: ``FILE: FIELD: MESSAGE (expected …, got …)``.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | None = None,
        field: str | None = None,
        expected: str | None = None,
        got: object = None,
    ) -> None:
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
            extra.append(f"got {short_repr(self.got)}")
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


class UnknownKindError(ProblemValidationError):
    """The ``kind`` is not one of the known problem kinds."""


class FormatVersionError(ProblemValidationError):
    """``format_version`` is missing or not a version this code reads."""


class UnknownKeyError(ProblemValidationError):
    """A key that the schema does not define (rejected, never ignored)."""


class MissingFieldError(ProblemValidationError):
    """A required field is absent."""


class FieldTypeError(ProblemValidationError):
    """A value has the wrong type (e.g. text where a number is expected)."""


class ArrayLengthError(ProblemValidationError):
    """An array has the wrong number of entries (e.g. 6 joint values for a 7-joint arm)."""


class QuaternionNormError(ProblemValidationError):
    """A quaternion of (near) zero norm, which is no rotation."""


class JointLimitError(ProblemValidationError):
    """A joint value outside the robot's position limits."""


class PlannerOptionsError(ProblemValidationError):
    """Planner options that the planner's options model rejects."""


# pydantic error types -> the typed error raised for them
_TYPE_ERRORS = {
    "float_type",
    "float_parsing",
    "int_type",
    "int_parsing",
    "int_from_float",
    "string_type",
    "bool_type",
    "bool_parsing",
    "list_type",
    "tuple_type",
    "dict_type",
    "model_type",
    "model_attributes_type",
    "finite_number",
    "mapping_type",
    "none_required",
}
_EXPECTED = {
    "float_type": "a number",
    "float_parsing": "a number",
    "finite_number": "a finite number",
    "int_type": "an integer",
    "int_parsing": "an integer",
    "int_from_float": "an integer",
    "string_type": "a string",
    "bool_type": "true or false",
    "bool_parsing": "true or false",
    "list_type": "a list",
    "tuple_type": "a list",
    "dict_type": "a mapping",
    "model_type": "a mapping",
    "mapping_type": "a mapping",
    "model_attributes_type": "a mapping",
}


# a union's member tag in a pydantic error location (``velocity.float``, ``x.list[float]``,
# ``x.function-after[check(), list[float]]``): not a key of the file, left out of field paths
_UNION_TAG = re.compile(r"^(float|int|str|bool|none|list\[.*\]|dict\[.*\]|tuple\[.*\]|function-\w+\[.*\]"
                        r"|constrained-\w+|nullable\[.*\]|lax-or-strict\[.*\])$")


def dotted_path(loc: tuple | list, prefix: str = "") -> str:
    """``('scene', 'obstacles', 2, 'pose')`` -> ``scene.obstacles[2].pose`` (after ``prefix``);
    union member tags that pydantic puts in a location are left out."""
    out = prefix
    for part in loc:
        if isinstance(part, str) and _UNION_TAG.match(part):
            continue
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


def from_validation_error(err, prefix: str = "", file: str | None = None, keys_at=None) -> ProblemError:
    """The first error of a pydantic ``ValidationError`` as a typed ``ProblemError``.

    ``prefix`` is prepended to the dotted field path (e.g. ``ik`` for a kind section, or
    ``planners[0].options``). ``keys_at(loc) -> list[str] | None`` may name the keys allowed
    at a location, so an unknown key's message lists them. Custom error types raised by the
    schema (``quaternion_norm``, ``format_version``) keep their own class; a ``field`` in the
    error context extends the path (used by model-level validators).
    """
    # an unknown key first: a misspelt key also shows up as a missing one
    errors = sorted(err.errors(), key=lambda e: e.get("type") != "extra_forbidden")
    e = errors[0]
    loc = tuple(e.get("loc", ()))
    ctx = e.get("ctx") or {}
    if isinstance(ctx.get("field"), str):
        loc = loc + (ctx["field"],)
    etype = e.get("type", "")
    field = dotted_path(loc, prefix) or "(top level)"
    got = ctx["value"] if "value" in ctx else e.get("input")
    more = f" (+{len(errors) - 1} more error{'s' if len(errors) > 2 else ''})" if len(errors) > 1 else ""
    if etype == "extra_forbidden":
        allowed = keys_at(loc[:-1]) if keys_at and "field" not in ctx else None
        expected = ("one of the keys " + ", ".join(allowed)) if allowed else None
        msg = e["msg"] if "field" in ctx else f"unknown key {loc[-1]!r}"
        return UnknownKeyError(msg + more, file=file, field=field, expected=expected)
    if etype == "missing":
        msg = e["msg"] if "field" in ctx else "missing required field"
        return MissingFieldError(msg + more, file=file, field=field)
    if etype in ("too_short", "too_long"):
        n_min, n_max = ctx.get("min_length"), ctx.get("max_length")

        def entries(n):
            return f"{n} entr{'y' if n == 1 else 'ies'}"

        if etype == "too_short" and "max_length" not in ctx:
            expected = f"at least {entries(n_min)}"
        elif etype == "too_long" and "min_length" not in ctx:
            expected = f"at most {entries(n_max)}"
        else:
            expected = entries(n_min if etype == "too_short" else n_max)
        actual = ctx.get("actual_length", len(got) if hasattr(got, "__len__") else None)
        return ArrayLengthError(
            f"wrong number of entries{more}",
            file=file,
            field=field,
            expected=expected,
            got=actual,
        )
    if etype == "array_length":
        return ArrayLengthError(
            f"wrong number of entries{more}",
            file=file,
            field=field,
            expected=ctx.get("expected"),
            got=ctx.get("actual"),
        )
    if etype == "quaternion_norm":
        return QuaternionNormError(
            e["msg"] + more,
            file=file,
            field=field,
            expected="a quaternion [x, y, z, w] of non-zero norm",
            got=got,
        )
    if etype == "format_version":
        return FormatVersionError(
            e["msg"] + more, file=file, field=field, expected=ctx.get("expected"), got=got
        )
    if etype in _TYPE_ERRORS:
        return FieldTypeError(
            f"wrong type{more}", file=file, field=field, expected=_EXPECTED.get(etype, e["msg"]), got=got
        )
    if etype == "literal_error":
        return ProblemValidationError(
            f"value not allowed{more}", file=file, field=field, expected=ctx.get("expected"), got=got
        )
    # comparison errors (greater_than, ...) and custom value errors: pydantic's message says it all
    msg = str(e.get("msg", "invalid value"))
    msg = msg.removeprefix("Value error, ")
    return ProblemValidationError(
        msg + more, file=file, field=field, got=got if not isinstance(got, dict) else None
    )


class UnknownOptionError(PlannerOptionsError, UnknownKeyError):
    """A planner option that the planner's options model does not define."""
