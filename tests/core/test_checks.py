"""The configuration checks, on values worked out by hand."""

import math
import re
from fractions import Fraction

import numpy as np
import pytest

from hrl.core import checks

NAN, INF = float("nan"), float("inf")


def message(value, **limits) -> str:
    with pytest.raises(ValueError) as info:
        checks.number("Owner", "field", value, **limits)
    return str(info.value)


@pytest.mark.parametrize("value", [0, 1, -3, 2.5, -1e300, 1e300, np.float64(0.5), np.int64(7),
                                   np.float32(1.5), np.int8(-2), Fraction(1, 3), 5e-324])
def test_a_finite_number_passes(value):
    assert checks.number("Owner", "field", value) is None


@pytest.mark.parametrize("value,shown", [
    (NAN, "nan"), (INF, "inf"), (-INF, "-inf"), (np.float64(NAN), "nan"),
    (np.float32(-INF), "-inf"), (True, "True"), (False, "False"), (np.bool_(True), "True"),
    ("5", "'5'"), (None, "None"), (1j, "1j"), ((1.0,), r"\(1.0,\)"),
    (np.array(1.0), r"array\(1\.\)"),
])
def test_anything_but_a_finite_number_fails(value, shown):
    text = message(value)
    assert re.fullmatch(f"Owner.field must be a finite number, got {shown}", text), text


def test_the_message_names_owner_field_range_and_value():
    assert message(NAN, low=0, low_open=True) == (
        "Owner.field must be a finite number in (0, inf), got nan")
    assert message(-0.5, low=0, high=1) == (
        "Owner.field must be a finite number in [0, 1], got -0.5")
    assert message(2, high=1.5, high_open=True) == (
        "Owner.field must be a finite number in (-inf, 1.5), got 2")
    assert message(2.5, low=1, integer=True) == (
        "Owner.field must be an integer in [1, inf), got 2.5")
    assert message(True, integer=True) == "Owner.field must be an integer, got True"


@pytest.mark.parametrize("value,limits,ok", [
    # closed ends hold their bound, open ends do not; just beyond fails either way
    (0, dict(low=0), True), (0.0, dict(low=0, low_open=True), False),
    (math.nextafter(0.0, 1.0), dict(low=0, low_open=True), True),
    (-1e-12, dict(low=0), False),
    (1, dict(high=1), True), (1.0, dict(high=1, high_open=True), False),
    (math.nextafter(1.0, 0.0), dict(high=1, high_open=True), True),
    (1.0000001, dict(high=1), False),
    (0.5, dict(low=0, high=1, low_open=True, high_open=True), True),
    (np.float64(1.0), dict(low=0, high=1), True), (np.int64(0), dict(low=0), True),
    (-INF, dict(high=0), False), (INF, dict(low=0), False),  # infinity is never in range
    (NAN, dict(low=0, high=1), False),
])
def test_range_ends(value, limits, ok):
    if ok:
        checks.number("Owner", "field", value, **limits)
    else:
        with pytest.raises(ValueError, match="Owner.field must be a finite number in"):
            checks.number("Owner", "field", value, **limits)


@pytest.mark.parametrize("value", [0, 7, -7, np.int64(3), np.uint8(3), 10**30])
def test_an_integer_passes(value):
    checks.number("Owner", "field", value, integer=True)


@pytest.mark.parametrize("value", [2.5, np.float64(0.1), 3.0, np.float64(4.0), True, False,
                                   np.bool_(False), NAN, INF, "3", Fraction(1, 2)])
def test_anything_but_an_integer_fails(value):
    with pytest.raises(ValueError, match="Owner.field must be an integer, got"):
        checks.number("Owner", "field", value, integer=True)


def test_an_integer_range():
    checks.number("O", "f", 1, low=1, integer=True)
    with pytest.raises(ValueError, match=r"O.f must be an integer in \[1, inf\), got 0"):
        checks.number("O", "f", 0, low=1, integer=True)
    with pytest.raises(ValueError, match=r"O.f must be an integer in \[1, 3\], got 4"):
        checks.number("O", "f", 4, low=1, high=3, integer=True)


def test_sequence():
    checks.sequence("O", "f", (1.0, np.float64(2.0)), length=2)
    checks.sequence("O", "f", [0, 1, 2], low=0)
    checks.sequence("O", "f", ())
    with pytest.raises(ValueError, match=r"O.f must be a tuple of 2 numbers, got \(1.0,\)"):
        checks.sequence("O", "f", (1.0,), length=2)
    with pytest.raises(ValueError, match=r"O.f must be a tuple of numbers, got '12'"):
        checks.sequence("O", "f", "12")
    with pytest.raises(ValueError, match=r"O.f\[1\] must be a finite number, got nan"):
        checks.sequence("O", "f", (1.0, NAN))
    with pytest.raises(ValueError, match=r"O.f\[0\] must be an integer in \[1, inf\), got 0"):
        checks.sequence("O", "f", (0, 5), low=1, integer=True)


def test_choice_and_flag():
    checks.choice("O", "f", "b", ("a", "b"))
    with pytest.raises(ValueError, match=r"O.f must be one of \('a', 'b'\), got 'c'"):
        checks.choice("O", "f", "c", ("a", "b"))
    with pytest.raises(ValueError, match=r"O.f must be one of \('a', 'b'\), got None"):
        checks.choice("O", "f", None, ["a", "b"])
    checks.flag("O", "f", True)
    checks.flag("O", "f", np.bool_(False))
    for bad in (0, 1, "yes", None):
        with pytest.raises(ValueError, match="O.f must be True or False, got"):
            checks.flag("O", "f", bad)


def test_fail():
    with pytest.raises(ValueError, match=r"^O.f must be positive, got -1$"):
        checks.fail("O", "f", -1, "positive")


def test_bandwidths_and_neighbourhoods_are_bounded_where_configured():
    from hrl.core.discovery import DiscoveryParams
    from hrl.core.hedger import HedgerParams
    from hrl.core.options import SubgoalOption

    assert checks.BANDWIDTH_MIN == 1e-6 and checks.NEIGHBOURS_MAX == 1000
    option = lambda h: SubgoalOption("o", (1.0, 1.0), ((0.0, 2.0), (0.0, 2.0)), h=h)  # noqa: E731
    for make in (HedgerParams, DiscoveryParams, option):
        make(h=1e-6)
        with pytest.raises(ValueError, match=r"\.h must be a finite number in \[1e-06, inf\), "
                                             r"got 1e-320"):
            make(h=1e-320)
    HedgerParams(k_max=1000)
    with pytest.raises(ValueError, match=r"HedgerParams.k_max must be an integer in "
                                         r"\[5, 1000\], got 1000000000"):
        HedgerParams(k_max=10**9)


@pytest.mark.parametrize("value", [0, 3, np.int64(2), np.uint8(1), np.array(3)])
def test_an_integer_action_in_range_passes_as_an_int(value):
    got = checks.action(value, ("a", "b", "c", "d"))
    assert type(got) is int and got == int(value)


@pytest.mark.parametrize("value, shown", [(4, "4"), (-1, "-1"), (1.7, "1.7"), (1.0, "1.0"),
                                          (True, "True"), (np.bool_(True), "True"),
                                          ("1", "'1'"), (None, "None"), (np.array([1]), "array")])
def test_anything_but_an_integer_action_in_range_fails_naming_the_actions(value, shown):
    with pytest.raises(ValueError) as err:
        checks.action(value, ("up", "down"))
    message = str(err.value)
    assert message.startswith("action must be an integer, one of 0 (up), 1 (down); got ")
    assert shown in message
