"""Arithmetic that gives the same bits on every machine we support, for the simulation's path.

numpy picks its machine code by processor: on one with AVX-512 its ``arctan2``, ``arccos`` and
friends run Intel's SVML routines instead of the C library's, and its ``@`` on small arrays takes
another BLAS kernel; both move results by an ulp, which the humanoid's chaotic physics turns
into other walks. The functions here compute the same values as the C library (Python's
``math``) and as exact IEEE operations, one element at a time, so that a result depends on the
inputs and the C library alone (glibc's libm picks its FMA variants on every x86-64-v3 and v4
processor alike). ``tests/core/test_exact.py`` checks them against exact rational arithmetic, and
``tests/jobs/test_bitwise.py`` that the humanoid's rows do not move when numpy's dispatched
functions are perturbed.
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np


def fma(a: float, b: float, c: float) -> float:
    """a·b + c rounded once, as the IEEE fused multiply-add (and a BLAS kernel with FMA) gives.

    Exact rational arithmetic, then one correctly rounded conversion; non-finite inputs give
    ``a * b + c``. (Unlike IEEE's, an exact zero is +0.0, and a result beyond the largest float
    raises OverflowError: neither happens on the path.)
    """
    a, b, c = float(a), float(b), float(c)
    if not (math.isfinite(a) and math.isfinite(b) and math.isfinite(c)):
        return a * b + c
    return float(Fraction(a) * Fraction(b) + Fraction(c))


def dot3_fma(a, b) -> float:
    """Σ a_j·b_j over three elements as a chain of fused multiply-adds, from the first.

    fma(a₂, b₂, fma(a₁, b₁, a₀·b₀)): how the BLAS kernel of a machine with FMA forms each entry
    of a small matrix product.
    """
    return fma(a[2], b[2], fma(a[1], b[1], float(a[0]) * float(b[0])))


def dot(a, b) -> float:
    """Σ a_j·b_j summed from the first, each product rounded (no fused multiply-add)."""
    total = 0.0
    for x, y in zip(a, b, strict=True):
        total += float(x) * float(y)
    return total


def atan2(y, x) -> np.ndarray:
    """``math.atan2`` element by element: the C library's."""
    y, x = np.broadcast_arrays(np.asarray(y, float), np.asarray(x, float))
    return np.array([math.atan2(p, q) for p, q in zip(y.ravel(), x.ravel(), strict=True)],
                    dtype=float).reshape(y.shape)


def sin(x) -> np.ndarray:
    """``math.sin`` element by element: the C library's."""
    return _each(math.sin, x)


def cos(x) -> np.ndarray:
    """``math.cos`` element by element: the C library's."""
    return _each(math.cos, x)


def _each(function, x) -> np.ndarray:
    x = np.asarray(x, float)
    return np.array([function(v) for v in x.ravel()], dtype=float).reshape(x.shape)


def acos(x: float) -> float:
    """``math.acos`` of ``x`` clamped to [−1, 1] (rounding can push a cosine past 1); NaN stays."""
    return math.acos(min(max(float(x), -1.0), 1.0))
