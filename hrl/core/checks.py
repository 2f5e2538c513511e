"""Checks of configuration fields, for the frozen configurations' ``__post_init__``.

Each check returns nothing or raises a ``ValueError`` that names the owner and the field, says
what is allowed and shows the value given: ``TwoRoomConfig.max_steps must be an integer in
[1, inf), got nan``. They only look: no value is ever converted or rounded.

A number is an ``int``, a ``float`` or a numpy number, never a ``bool`` (nor a string); it must
be finite. An integer is an ``int`` or a numpy integer: not a float, even a whole one (``runs=3.0``
would fail later, in ``range``).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Sequence

import numpy as np

#: The smallest Gaussian bandwidth h a configuration may give (HEDGER's kernel, an option's β,
#: discovery's concepts), in the state's units: every kernel divides by h², which for h below
#: about 1e-154 is 0, and a bandwidth of a micrometre is already far below any state's spacing.
BANDWIDTH_MIN = 1e-6
#: The most neighbours a prediction may use: every query allocates k_max rows, so a value such as
#: 10⁹ would exhaust memory; no experiment's neighbourhood comes near it (Table 2.1: 10).
NEIGHBOURS_MAX = 1000


def fail(owner: str, field: str, value, allowed: str) -> None:
    """Raises ``ValueError("{owner}.{field} must be {allowed}, got {value}")``."""
    raise ValueError(f"{owner}.{field} must be {allowed}, got {_show(value)}")


def _show(value) -> str:
    if isinstance(value, (numbers.Number, np.bool_)):
        return str(value)  # nan, inf, 2.5, True and numpy's plainly, not np.float64(nan)
    return repr(value)  # strings quoted, None, tuples


def _is_number(value) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_))


def _interval(low, high, low_open: bool, high_open: bool) -> str:
    left = "(" if low is None or low_open else "["
    right = ")" if high is None or high_open else "]"
    return f"{left}{'-inf' if low is None else low}, {'inf' if high is None else high}{right}"


def number(owner: str, field: str, value, *, low=None, high=None, low_open: bool = False,
           high_open: bool = False, integer: bool = False) -> None:
    """A ValueError unless ``value`` is a finite number (an integer if ``integer``) in range.

    The range is [low, high], each end open if ``low_open``/``high_open``; None leaves it
    unbounded.
    """
    kind = "an integer" if integer else "a finite number"
    if low is not None or high is not None:
        kind += " in " + _interval(low, high, low_open, high_open)
    if not _is_number(value) or not math.isfinite(value):
        fail(owner, field, value, kind)
    if integer and not isinstance(value, numbers.Integral):
        fail(owner, field, value, kind)
    if low is not None and (value <= low if low_open else value < low):
        fail(owner, field, value, kind)
    if high is not None and (value >= high if high_open else value > high):
        fail(owner, field, value, kind)


def sequence(owner: str, field: str, value, *, length: int | None = None, **limits) -> None:
    """A ValueError unless ``value`` is a tuple or list (of ``length`` items) of numbers.

    Every item must pass :func:`number` with ``limits``; its field is named ``field[i]``.
    """
    if not isinstance(value, (tuple, list)) or (length is not None and len(value) != length):
        fail(owner, field, value, f"a tuple of {'' if length is None else f'{length} '}numbers")
    for i, item in enumerate(value):
        number(owner, f"{field}[{i}]", item, **limits)


def choice(owner: str, field: str, value, allowed: Sequence) -> None:
    """A ValueError unless ``value`` is one of ``allowed``."""
    if not isinstance(value, str) or value not in allowed:
        fail(owner, field, value, f"one of {tuple(allowed)}")


def flag(owner: str, field: str, value) -> None:
    """A ValueError unless ``value`` is a bool (a Python or a numpy one)."""
    if not isinstance(value, (bool, np.bool_)):
        fail(owner, field, value, "True or False")


def bandwidth(owner: str, field: str, value) -> None:
    """A ValueError unless ``value`` is a bandwidth: a finite number of at least BANDWIDTH_MIN."""
    number(owner, field, value, low=BANDWIDTH_MIN)


def action(value, names: Sequence[str]) -> int:
    """An environment's action as an ``int``: the one contract of every world's ``step``.

    An action is an integer (an ``int``, a numpy integer or a 0-d integer array; not a
    ``bool``, nor a float, even a whole one) in ``0..len(names) - 1``; anything else raises a
    ``ValueError`` naming the actions and the value given, as dm_env's discrete worlds do.
    """
    if isinstance(value, np.ndarray) and value.ndim == 0:
        value = value[()]
    if (not isinstance(value, numbers.Integral) or isinstance(value, (bool, np.bool_))
            or not 0 <= value < len(names)):
        listed = ", ".join(f"{i} ({n})" for i, n in enumerate(names))
        raise ValueError(f"action must be an integer, one of {listed}; got {_show(value)}")
    return int(value)
