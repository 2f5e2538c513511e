"""Appendix A's functions: the sine identities (eq. A.6 against the identity that holds), the
metrics of eqs. A.7–A.10 and the kernels of eqs. A.11–A.12."""

import numpy as np
import pytest

from hrl.analysis import functions as fn
from hrl.analysis import thesis
from hrl.core import reference


def test_sine_wave_is_eq_a4_at_hand_worked_points():
    p = thesis.FIG_A_1  # A = 2, T = 3, φ = π/4, C = 1
    # t = 0: 2 sin(π/4) + 1 = 1 + √2; t = 3/8: the argument is π/4 + π/4 = π/2, the crest 3
    assert fn.sine_wave(0.0, **p) == pytest.approx(1 + np.sqrt(2), rel=1e-15)
    assert fn.sine_wave(3 / 8, **p) == pytest.approx(3.0, rel=1e-15)
    t = np.linspace(0, 9, 91)
    assert np.allclose(fn.sine_wave(t + 3.0, **p), fn.sine_wave(t, **p))  # period T
    with pytest.raises(ValueError, match="period"):
        fn.sine_wave(t, 1.0, 0.0, 0.0, 0.0)


def test_sine_wave_is_the_gaits_eq_1_1_term():
    gait = pytest.importorskip("hrl.envs.field3d.gait")
    t = np.linspace(0, 2, 41)
    args = (4.0, 0.5, 0.3, 60.0)
    assert np.array_equal(fn.sine_wave(t, *args), gait.sinusoid(t, *args))


def test_identity_holds_on_random_waves_and_fit_recovers_it():
    rng = np.random.default_rng(3)
    t = np.linspace(0, 10, 257)
    for _ in range(50):
        a1, a2 = rng.uniform(-3, 3, 2)
        p1, p2 = rng.uniform(-np.pi, np.pi, 2)
        period = rng.uniform(0.5, 6)
        r, psi = fn.sine_sum_identity(a1, p1, a2, p2)
        total = fn.sine_sum(t, [(a1, period, p1, 0.0), (a2, period, p2, 0.0)])
        assert np.allclose(total, fn.sine_wave(t, r, period, psi, 0.0), atol=1e-12)
        amp, phase, offset = fn.fit_sine(t, total, period)
        assert amp == pytest.approx(r, abs=1e-10) and offset == pytest.approx(0.0, abs=1e-10)
        if r > 1e-6:
            assert np.cos(phase - psi) == pytest.approx(1.0, abs=1e-9)


def test_identity_with_equal_amplitudes_is_sum_to_product():
    # sin x + sin y = 2 sin((x + y)/2) cos((x − y)/2): R = 2a|cos((φ1 − φ2)/2)|, ψ = (φ1 + φ2)/2
    r, psi = fn.sine_sum_identity(1.5, 0.4, 1.5, 1.2)
    assert r == pytest.approx(3.0 * np.cos(0.4), rel=1e-14)
    assert psi == pytest.approx(0.8, rel=1e-14)


def test_eq_a6_as_printed_fails_on_its_own_fig_a2():
    (a1, period, p1, c1), (a2, _, p2, c2) = thesis.FIG_A_2  # 2, 5, 0, 1 and 2.5, 5, π, 0
    amp, phase = fn.sine_sum_as_printed(a1, p1, a2, p2)
    # 2 sqrt(4 + 6.25) cos(−π/2) = 0: as printed, the sum would be the constant C1 + C2 = 1
    assert amp == pytest.approx(0.0, abs=1e-14) and phase == pytest.approx(np.pi / 2)
    # the identity that holds: R = sqrt(4 + 6.25 − 10) = 0.5, ψ = π, i.e. 1 − 0.5 sin(2πt/5)
    r, psi = fn.sine_sum_identity(a1, p1, a2, p2)
    assert r == pytest.approx(0.5, rel=1e-14) and psi == pytest.approx(np.pi, rel=1e-14)
    t = np.linspace(0, 15, 1501)
    total = fn.sine_sum(t, thesis.FIG_A_2)
    assert np.allclose(total, 1.0 - 0.5 * np.sin(2 * np.pi * t / 5), atol=1e-14)
    assert fn.fit_sine(t, total, period) == pytest.approx((0.5, np.pi, 1.0), abs=1e-12)
    printed = fn.sine_wave(t, amp, period, phase, c1 + c2)
    assert np.abs(total - printed).max() == pytest.approx(0.5, abs=1e-12)
    # and with equal amplitudes A.6 is still √2 too large: 2√2·a·cos(…) against 2a·cos(…)
    assert fn.sine_sum_as_printed(1.0, 0.0, 1.0, 0.0)[0] == pytest.approx(2 * np.sqrt(2))
    assert fn.sine_sum_identity(1.0, 0.0, 1.0, 0.0)[0] == pytest.approx(2.0)


def test_metrics_by_hand_and_as_limits():
    a, b = np.array([1.0, 1.0]), np.array([6.0, 4.0])
    assert fn.manhattan(a, b) == 8.0
    assert fn.euclidean(a, b) == pytest.approx(np.sqrt(34.0), rel=1e-15)
    assert fn.chebyshev(a, b) == 5.0
    # the absolute value matters for p = 1 (eq. A.9 as printed would give Σ(a − b) = −8)
    assert fn.minkowski(a, b, 1) == fn.minkowski(b, a, 1) == 8.0
    # p → ∞ tends to Chebyshev: (3^p + 5^p)^(1/p) = 5 (1 + 0.6^p)^(1/p) decreases to 5
    assert fn.minkowski(a, b, 20) == pytest.approx(5 * (1 + 0.6**20) ** (1 / 20), rel=1e-14)
    assert fn.minkowski(a, b, 10) > fn.minkowski(a, b, 20) > fn.minkowski(a, b, 40) > 5.0
    # the Euclidean distance is HEDGER's search metric
    rng = np.random.default_rng(0)
    states, x = rng.uniform(0, 50, (40, 2)), rng.uniform(0, 50, 2)
    idx, dist = reference.nearest(states, x, 40, np.inf)
    assert np.allclose(fn.euclidean(states[idx], x), dist, rtol=1e-15)
    with pytest.raises(ValueError, match="p >= 1"):
        fn.minkowski(a, b, 0.5)


def test_kernels_by_hand():
    d = np.array([0.0, 5.0, 10.0, 15.0])
    assert fn.triangular_kernel(d, 10.0).tolist() == [1.0, 0.5, 0.0, 0.0]
    assert fn.gaussian_kernel(d, 10.0) == pytest.approx(np.exp([0.0, -0.25, -1.0, -2.25]))
    assert np.array_equal(fn.gaussian_kernel(d, 10.0), reference.gaussian_weights(d, 10.0))
    assert fn.uniform_kernel(d).tolist() == [1.0] * 4
    for kernel in (fn.triangular_kernel, fn.gaussian_kernel):
        with pytest.raises(ValueError, match="bandwidth"):
            kernel(d, 0.0)
