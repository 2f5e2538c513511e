"""The thesis's Appendix A: sines (eqs. A.1–A.6), distances (A.7–A.10) and kernels (A.11–A.12).

Pure numpy; the figures of Appendix A are drawn from these. The Gaussian kernel is HEDGER's own
(:func:`hrl.core.reference.gaussian_weights`), so that the figure shows the weights the agent uses.

Eq. A.6 of the thesis, which writes the sum of two sines of one period as a single sine, is kept
here as printed (:func:`sine_sum_as_printed`) beside the identity that holds
(:func:`sine_sum_identity`): the two differ, and the book's Appendix A page measures by how much.
"""

from __future__ import annotations

import numpy as np

from hrl.core.reference import gaussian_weights


def sine_wave(t, amplitude: float, period: float, phase: float, offset: float) -> np.ndarray:
    """Eq. A.4: ``y(t) = A sin(2π t / T + φ) + C`` (the same wave as the gait's eq. 1.1 terms)."""
    if not period > 0:
        raise ValueError(f"period must be > 0, got {period}")
    return amplitude * np.sin(2.0 * np.pi * np.asarray(t, float) / period + phase) + offset


def sine_sum(t, terms) -> np.ndarray:
    """Eq. A.5: ``Σ_i A_i sin(2π t / T_i + φ_i) + C_i`` for ``terms`` of (A, T, φ, C)."""
    t = np.asarray(t, float)
    out = np.zeros(t.shape)
    for amplitude, period, phase, offset in terms:
        out = out + sine_wave(t, amplitude, period, phase, offset)
    return out


def sine_sum_as_printed(a1: float, phi1: float, a2: float, phi2: float) -> tuple[float, float]:
    """Eq. A.6 as the thesis prints it: the sum of two sines of one period as one sine.

    Returns ``(A, φ)`` with ``A = 2 sqrt(A₁² + A₂²) cos((φ₁ − φ₂)/2)`` and ``φ = (φ₁ + φ₂)/2``.
    This does not hold in general (see :func:`sine_sum_identity`); the offsets C_i are not part
    of it (they add up separately).
    """
    return (2.0 * np.sqrt(a1**2 + a2**2) * np.cos(0.5 * (phi1 - phi2)), 0.5 * (phi1 + phi2))


def sine_sum_identity(a1: float, phi1: float, a2: float, phi2: float) -> tuple[float, float]:
    """The identity that holds: ``A₁ sin(θ + φ₁) + A₂ sin(θ + φ₂) = R sin(θ + ψ)`` for all θ.

    ``R = sqrt(A₁² + A₂² + 2 A₁ A₂ cos(φ₁ − φ₂))`` and ``ψ = atan2(A₁ sin φ₁ + A₂ sin φ₂,
    A₁ cos φ₁ + A₂ cos φ₂)`` (the sum of the two phasors). With A₁ = A₂ = a it is the
    sum-to-product formula, ``R sin(θ + ψ) = 2a cos((φ₁ − φ₂)/2) sin(θ + (φ₁ + φ₂)/2)``.

    Returns ``(R, ψ)``, R >= 0 and ψ in (−π, π].
    """
    x = a1 * np.cos(phi1) + a2 * np.cos(phi2)
    y = a1 * np.sin(phi1) + a2 * np.sin(phi2)
    return float(np.hypot(x, y)), float(np.arctan2(y, x))


def fit_sine(t, y, period: float) -> tuple[float, float, float]:
    """The sine of a known period that fits samples ``y(t)`` best, by least squares.

    Fits ``y ≈ p sin(2πt/T) + q cos(2πt/T) + C`` and returns ``(A, φ, C)`` of eq. A.4 with
    A >= 0 (``A sin(θ + φ) = A cos φ sin θ + A sin φ cos θ``, so p = A cos φ, q = A sin φ).
    Exact for samples of one sine over at least three distinct phases.
    """
    theta = 2.0 * np.pi * np.asarray(t, float) / period
    design = np.column_stack([np.sin(theta), np.cos(theta), np.ones_like(theta)])
    (p, q, c), *_ = np.linalg.lstsq(design, np.asarray(y, float), rcond=None)
    return float(np.hypot(p, q)), float(np.arctan2(q, p)), float(c)


def minkowski(a, b, p: float) -> np.ndarray:
    """Eq. A.9, the Minkowski distance ``(Σ_i |a_i − b_i|^p)^(1/p)``, over the last axis.

    p = 1 is the Manhattan distance (eq. A.7), p = 2 the Euclidean (eq. A.8) and p = ∞ the
    Chebyshev distance (eq. A.10, ``max_i |a_i − b_i|``). The thesis prints eqs. A.9–A.10
    without the absolute value; for odd p it is needed (p = 1 would otherwise give
    ``Σ_i (a_i − b_i)``, which can be negative).
    """
    if not p >= 1:
        raise ValueError(f"a metric needs p >= 1, got {p}")
    diff = np.abs(np.asarray(a, float) - np.asarray(b, float))
    if np.isinf(p):
        return diff.max(axis=-1)
    return np.sum(diff**p, axis=-1) ** (1.0 / p)


def manhattan(a, b) -> np.ndarray:
    """Eq. A.7: ``Σ_i |a_i − b_i|``."""
    return minkowski(a, b, 1)


def euclidean(a, b) -> np.ndarray:
    """Eq. A.8: ``sqrt(Σ_i (a_i − b_i)²)``, the metric of the thesis (and of HEDGER's search)."""
    return minkowski(a, b, 2)


def chebyshev(a, b) -> np.ndarray:
    """Eq. A.10: ``max_i |a_i − b_i|``."""
    return minkowski(a, b, np.inf)


def uniform_kernel(distance) -> np.ndarray:
    """The uniform kernel of §A.3: 1 for every point."""
    return np.ones(np.shape(distance))


def triangular_kernel(distance, h: float) -> np.ndarray:
    """Eq. A.11: ``1 − dist/h`` where ``dist < h``, else 0."""
    if not h > 0:
        raise ValueError(f"bandwidth h must be > 0, got {h}")
    d = np.asarray(distance, float)
    return np.where(d < h, 1.0 - d / h, 0.0)


def gaussian_kernel(distance, h: float) -> np.ndarray:
    """Eq. A.12: ``exp(−dist² / h²)``, HEDGER's weights (``reference.gaussian_weights``)."""
    if not h > 0:
        raise ValueError(f"bandwidth h must be > 0, got {h}")
    return gaussian_weights(np.asarray(distance, float), h)
