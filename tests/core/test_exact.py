"""Tests of the machine-independent arithmetic: against hand-worked values and exact rationals."""

import math
from fractions import Fraction

import numpy as np
import pytest

from hrl.core import exact


def test_fma_rounds_once():
    # 0.1 is 3602879701896397 / 2**55, so 0.1 * 10 is 1 + 2**-54 exactly: a separate product
    # rounds it to 1.0 (and 0.1 * 10 - 1 == 0); one rounding at the end keeps the 2**-54.
    assert 0.1 * 10 - 1 == 0.0
    assert exact.fma(0.1, 10, -1) == float(Fraction(0.1) * 10 - 1) == 2.0 ** -54
    # Products that are exact: the fused and the plain sums agree.
    assert exact.fma(3.0, 5.0, -7.5) == 7.5
    assert exact.fma(-2.0, 0.25, 0.5) == 0.0


@pytest.mark.parametrize("seed", range(3))
def test_fma_is_the_float_nearest_the_exact_value(seed):
    rng = np.random.default_rng(seed)
    for a, b, c in rng.normal(size=(500, 3)) * rng.choice([1e-3, 1.0, 1e3], size=(500, 3)):
        got = exact.fma(a, b, c)
        true = Fraction(a) * Fraction(b) + Fraction(c)
        error = abs(Fraction(got) - true)
        # No float is nearer: both neighbours are at least as far.
        assert error <= abs(Fraction(math.nextafter(got, math.inf)) - true)
        assert error <= abs(Fraction(math.nextafter(got, -math.inf)) - true)


def test_fma_of_non_finite_inputs_is_the_plain_expression():
    assert exact.fma(math.inf, 2.0, 1.0) == math.inf
    assert math.isnan(exact.fma(math.nan, 2.0, 1.0))


def test_dot3_fma_is_a_chain_from_the_first_element():
    a, b = (0.1, 3.0, -1.0), (10.0, 1.0 / 3.0, 1.0)
    first = 0.1 * 10.0  # rounded: 1.0
    assert exact.dot3_fma(a, b) == exact.fma(-1.0, 1.0, exact.fma(3.0, 1.0 / 3.0, first))
    # Another order rounds otherwise: the chain is not a plain sum.
    assert exact.dot3_fma((0.1, 1.0, 0.0), (10.0, -1.0, 0.0)) == 0.0
    assert exact.dot3_fma((1.0, 0.1, 0.0), (-1.0, 10.0, 0.0)) == float(Fraction(0.1) * 10 - 1)


def test_dot_sums_rounded_products_from_the_first():
    assert exact.dot((1e16, 1.0, -1e16), (1.0, 1.0, 1.0)) == 0.0  # (1e16 + 1) rounds to 1e16
    assert exact.dot((1e16, -1e16, 1.0), (1.0, 1.0, 1.0)) == 1.0
    with pytest.raises(ValueError):
        exact.dot((1.0, 2.0), (1.0,))


def test_atan2_is_the_c_librarys_element_by_element():
    rng = np.random.default_rng(0)
    y, x = rng.normal(size=(2, 3, 4))
    got = exact.atan2(y, x)
    assert got.shape == (3, 4)
    expected = [math.atan2(p, q) for p, q in zip(y.ravel(), x.ravel(), strict=True)]
    assert [float(v) for v in got.ravel()] == expected
    assert exact.atan2(1.0, 0.0) == math.pi / 2 and exact.atan2(0.0, -1.0) == math.pi
    assert exact.atan2(np.ones(2), 1.0).tolist() == [math.pi / 4] * 2  # broadcast


def test_acos_clamps_a_rounded_cosine():
    assert exact.acos(1.0 + 2.0 ** -52) == 0.0
    assert exact.acos(-1.0 - 2.0 ** -52) == math.pi
    assert exact.acos(0.5) == math.acos(0.5)


def test_acos_keeps_nan():
    assert math.isnan(exact.acos(math.nan))


def test_sin_and_cos_are_the_c_librarys_element_by_element():
    x = np.random.default_rng(1).uniform(-10, 10, size=(5, 3))
    assert exact.sin(x).shape == (5, 3) and exact.cos(x[0]).shape == (3,)
    assert exact.sin(x).ravel().tolist() == [math.sin(v) for v in x.ravel()]
    assert exact.cos(x).ravel().tolist() == [math.cos(v) for v in x.ravel()]
    assert exact.sin(0.5) == math.sin(0.5)  # a 0-d array
