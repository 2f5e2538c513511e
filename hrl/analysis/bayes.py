"""Bayes' theorem as the thesis's Appendix B uses it: posteriors (B.1), MAP and ML (B.3–B.4).

Pure numpy. Events B_i are indexed along the last axis; evidence pieces A_j along the first.
"""

from __future__ import annotations

import numpy as np


def _probabilities(values, name: str) -> np.ndarray:
    values = np.asarray(values, float)
    if values.ndim < 1 or not np.all((values >= 0) & (values <= 1)):
        raise ValueError(f"{name} must be probabilities in [0, 1], got {values}")
    return values


def evidence(priors, likelihoods) -> float:
    """B.1's denominator: ``P(A) = Σ_i P(B_i) P(A | B_i)``."""
    priors = _probabilities(priors, "priors")
    likelihoods = _probabilities(likelihoods, "likelihoods")
    return float(np.sum(priors * likelihoods))


def posterior(priors, likelihoods) -> np.ndarray:
    """Eq. B.1: ``P(B_i | A) = P(B_i) P(A | B_i) / Σ_k P(B_k) P(A | B_k)`` for every i.

    Args:
        priors: ``P(B_i)`` of mutually exclusive events that cover every case (they sum to 1).
        likelihoods: ``P(A | B_i)``, the probability of the evidence under each event.
    """
    priors = _probabilities(priors, "priors")
    likelihoods = _probabilities(likelihoods, "likelihoods")
    if not np.isclose(priors.sum(), 1.0, rtol=0, atol=1e-12):
        raise ValueError(f"priors must sum to 1, got {priors.sum()}")
    joint = priors * likelihoods
    total = joint.sum()
    if not total > 0:
        raise ValueError("the evidence has probability 0 under every event")
    return joint / total


def map_estimate(priors, likelihoods) -> int:
    """Eq. B.3: the index i of maximal ``P(B_i) P(A | B_i)``, the maximum a posteriori."""
    return int(np.argmax(posterior(priors, likelihoods)))


def ml_estimate(likelihoods) -> int:
    """Eq. B.4: the index i of maximal ``P(A | B_i)``, the maximum likelihood (equal priors)."""
    return int(np.argmax(_probabilities(likelihoods, "likelihoods")))


def independent_likelihood(likelihoods) -> np.ndarray:
    """Eq. B.6: ``P(A₁ ∧ … ∧ A_n | B_i) = Π_j P(A_j | B_i)`` for pieces independent given B_i.

    ``likelihoods`` has shape (n, events): row j holds ``P(A_j | B_i)`` for every i.
    """
    likelihoods = _probabilities(likelihoods, "likelihoods")
    return np.prod(np.atleast_2d(likelihoods), axis=0)


def posterior_product(likelihoods) -> np.ndarray:
    """Eq. B.7's last line: ``Π_j P(B_i | A_j)``, each factor from eq. B.1 with equal priors.

    Its argmax over i is the ML estimate of the joint evidence, which chapter 4's diverse
    density uses; as a product of posteriors it is not itself a probability.
    """
    likelihoods = np.atleast_2d(_probabilities(likelihoods, "likelihoods"))
    events = likelihoods.shape[1]
    equal = np.full(events, 1.0 / events)
    return np.prod([posterior(equal, row) for row in likelihoods], axis=0)
