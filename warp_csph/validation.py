"""Parameter checks shared by scenes and configurations.

Each check reads named fields of a parameter object and raises ``ValueError`` with a message that names the
field (``<prefix>.<field>``) and shows the offending value, so bad input is refused at construction with
the same wording everywhere. ``prefix`` is the scene (or object) name the user typed.
"""

import math
import numbers
from collections.abc import Iterable


def _is_number(v) -> bool:
    return isinstance(v, numbers.Real) and not isinstance(v, bool)


def _fail(prefix: str, name: str, rule: str, value, why: str = "") -> None:
    label = f"{prefix}.{name}" if prefix else name
    note = f" ({why})" if why else ""
    raise ValueError(f"{label} must be {rule}{note}, got {value!r}")


def real(name: str, value) -> float:
    """``value`` as a finite float (numbers, numpy scalars, numeric strings), or a ValueError naming ``name``."""
    try:
        f = float(value)
    except (TypeError, ValueError):
        raise ValueError(f"{name} must be a real number, got {value!r}") from None
    if not math.isfinite(f):
        raise ValueError(f"{name} must be finite, got {value!r}")
    return f


def finite(prefix: str, obj, *names: str) -> None:
    """Each field is a finite number."""
    for name in names:
        v = getattr(obj, name)
        if not (_is_number(v) and math.isfinite(v)):
            _fail(prefix, name, "finite", v)


def positive(prefix: str, obj, *names: str) -> None:
    """Each field is a finite number > 0."""
    for name in names:
        v = getattr(obj, name)
        if not (_is_number(v) and math.isfinite(v) and v > 0.0):
            _fail(prefix, name, "finite and > 0", v)


def non_negative(prefix: str, obj, *names: str, default: float | None = None, why: str = "") -> None:
    """Each field is a finite number >= 0, or exactly ``default`` (a sentinel such as -1 meaning 'derive
    it'; ``why`` says so in the message)."""
    for name in names:
        v = getattr(obj, name)
        if default is not None and v == default:
            continue
        if not (_is_number(v) and math.isfinite(v) and v >= 0.0):
            _fail(prefix, name, "finite and >= 0", v, why)


def interval(prefix: str, obj, name: str, lo: float, hi: float, closed: str = "[]", why: str = "") -> None:
    """The field lies in the interval from lo to hi; ``closed`` is two of '[', '(' and ']', ')'."""
    v = getattr(obj, name)
    ok_lo = (v >= lo) if closed[0] == "[" else (v > lo)
    ok_hi = (v <= hi) if closed[1] == "]" else (v < hi)
    if not (_is_number(v) and math.isfinite(v) and ok_lo and ok_hi):
        _fail(prefix, name, f"in {closed[0]}{lo:g}, {hi:g}{closed[1]}", v, why)


def count(prefix: str, obj, name: str, minimum: int, why: str = "") -> None:
    """The field is an integer >= minimum (a particle count, a resolution, a seed)."""
    v = getattr(obj, name)
    if not (isinstance(v, numbers.Integral) and not isinstance(v, bool) and v >= minimum):
        _fail(prefix, name, f"an integer >= {minimum}", v, why)


def choice(prefix: str, obj, name: str, choices: Iterable) -> None:
    """The field is one of ``choices``."""
    choices = tuple(choices)
    v = getattr(obj, name)
    if v not in choices:
        _fail(prefix, name, f"one of {choices}", v)
