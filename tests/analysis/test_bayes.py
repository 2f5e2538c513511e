"""Appendix B: Bayes' theorem, its worked example (eq. B.2), MAP against ML, and eq. B.7."""

import itertools

import numpy as np
import pytest

from hrl.analysis import bayes, thesis


def blood_test():
    ex = thesis.BAYES_B_2
    priors = np.array([ex["prior"], 1.0 - ex["prior"]])  # infected, healthy
    likelihoods = np.array([ex["p_positive_infected"], ex["p_positive_healthy"]])
    return priors, likelihoods


def test_worked_example_b2():
    priors, likelihoods = blood_test()
    post = bayes.posterior(priors, likelihoods)
    # by hand: 0.99e-6 / (0.99e-6 + 0.999999 · 0.05) = 0.99e-6 / 0.05000094 = 1.97996…·10⁻⁵
    assert post[0] == pytest.approx(0.99e-6 / 0.05000094, rel=1e-12)
    assert float(f"{post[0]:.3g}") == thesis.BAYES_B_2["posterior"]  # the thesis's 1.98·10⁻⁵
    assert post.sum() == pytest.approx(1.0, rel=1e-15)
    assert bayes.evidence(priors, likelihoods) == pytest.approx(0.05000094, rel=1e-12)


def test_map_and_ml_disagree_on_the_example():
    priors, likelihoods = blood_test()
    assert bayes.map_estimate(priors, likelihoods) == 1  # healthy: the prior outweighs the test
    assert bayes.ml_estimate(likelihoods) == 0  # infected: 0.99 > 0.05
    # with equal priors MAP is ML (eq. B.4)
    assert bayes.map_estimate([0.5, 0.5], likelihoods) == 0


def test_independent_evidence_and_eq_b7():
    priors, likelihoods = blood_test()
    # two independent positive tests: P(T∧T | B) = P(T | B)², eq. B.6
    both = bayes.independent_likelihood([likelihoods, likelihoods])
    assert both == pytest.approx(likelihoods**2)
    # posterior after two tests equals updating twice
    once = bayes.posterior(priors, likelihoods)
    assert bayes.posterior(priors, both) == pytest.approx(bayes.posterior(once, likelihoods))
    # eq. B.7: with equal priors, argmax Π P(A_j|B_i) = argmax Π P(B_i|A_j), and the two
    # products differ by a factor that does not depend on i
    rng = np.random.default_rng(7)
    for n, events in itertools.product((1, 2, 5), (2, 3, 6)):
        lik = rng.uniform(0.01, 1.0, (n, events))
        a, b = bayes.independent_likelihood(lik), bayes.posterior_product(lik)
        assert np.argmax(a) == np.argmax(b)
        ratio = a / b
        assert np.allclose(ratio, ratio[0], rtol=1e-12)
        assert ratio[0] == pytest.approx(np.prod(lik.sum(axis=1)), rel=1e-12)


def test_refuses_what_is_not_a_distribution():
    with pytest.raises(ValueError, match="sum to 1"):
        bayes.posterior([0.5, 0.4], [0.1, 0.2])
    with pytest.raises(ValueError, match="probabilities"):
        bayes.posterior([1.5, -0.5], [0.1, 0.2])
    with pytest.raises(ValueError, match="probability 0"):
        bayes.posterior([0.5, 0.5], [0.0, 0.0])
