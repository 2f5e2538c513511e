"""HEDGER's maths, plainly: the numpy reference that the compiled kernels are checked against.

Brute-force neighbours (:func:`nearest`), the Gaussian kernel (:func:`gaussian_weights`),
Cook's hidden-extrapolation test (:func:`hull_inside`), the two predictions
(:func:`weighted_average`, :func:`local_regression`) and Algorithm 2's rule
(:func:`learning_rule`, :func:`neighbour_rule`), each a small pure function. Neighbourhoods come
in stacks of m, each of k rows (padded rows have mask False or weight 0).
:class:`hrl.core.hedger.QFunction` runs these with ``compiled=False``; :mod:`hrl.core.kernels`
computes the same numbers one query at a time, and compiles the rule itself.
"""

from __future__ import annotations

import numpy as np

#: Eigenvalues of a Gram or scatter matrix at or below this fraction of the largest are taken as
#: zero, which makes the inverses of eq. 2.15 and of the LWR normal equations pseudo-inverses for
#: rank-deficient neighbourhoods (states on the 5 m lattice are often collinear).
RANK_RTOL = 1e-10
#: Relative slack on the hull test's ``<=``: a query that coincides with a neighbour has exactly
#: that neighbour's leverage, and rounding must not decide whether it is inside.
HULL_RTOL = 1e-9



def nearest(states: np.ndarray, x: np.ndarray, k_max: int, d_max: float
            ) -> tuple[np.ndarray, np.ndarray]:
    """Brute force: the at most ``k_max`` rows of ``states`` within ``d_max`` of ``x``.

    Distances are Euclidean, d = sqrt(Σ_j (s_j − x_j)²), and ``d <= d_max`` is inclusive; rows
    come nearest first, and among rows at exactly the same distance the lower index first.

    Returns:
        ``(indices, distances)`` of the rows found, each of length <= k_max.
    """
    d = np.sqrt(np.sum(np.square(states - x), axis=1))
    found = np.flatnonzero(d <= d_max)
    found = found[np.lexsort((found, d[found]))][:k_max]
    return found, d[found]


def gaussian_weights(distances: np.ndarray, h: float) -> np.ndarray:
    """The Gaussian kernel of eq. 2.24, exp(-(d/h)²)."""
    return np.exp(-np.square(np.asarray(distances) / h))


def _pinv_quadratic_forms(gram: np.ndarray, vectors: np.ndarray) -> np.ndarray:
    """``vᵀ G⁺ v`` for each vector v (..., n, p) against its stack's Gram matrix G (..., p, p)."""
    eigval, eigvec = np.linalg.eigh(gram)
    keep = eigval > RANK_RTOL * eigval[..., -1:]
    inv = np.where(keep, 1.0 / np.where(keep, eigval, 1.0), 0.0)
    proj = vectors @ eigvec  # coordinates in the eigenbasis
    return np.einsum("...np,...p->...n", np.square(proj), inv)


def hull_inside(neighbours: np.ndarray, mask: np.ndarray, query: np.ndarray,
                intercept: bool = True) -> np.ndarray:
    """Cook's hidden-extrapolation test (eq. 2.20): is each query inside its neighbours' ellipse?

    With ``intercept`` the rows are K̃ = [K 1] and the query x̃ = [x 1] (the ledger's reading);
    without it, K and x as eq. 2.20 prints them. Inside iff x̃ᵀ(K̃ᵀK̃)⁺x̃ <= max_i v_ii with
    V = K̃(K̃ᵀK̃)⁺K̃ᵀ, up to a relative slack of :data:`HULL_RTOL`.

    Args:
        neighbours: (m, k, d) neighbour states; rows where ``mask`` is False are ignored.
        mask: (m, k) which rows are real neighbours.
        query: (m, d) the query states.
        intercept: whether to add the intercept column.

    Returns:
        (m,) boolean array.
    """
    rows = np.where(mask[..., None], neighbours, 0.0)
    x = query[:, None, :]
    if intercept:
        rows = np.concatenate([rows, mask[..., None].astype(float)], axis=-1)
        x = np.concatenate([x, np.ones(x.shape[:-1] + (1,))], axis=-1)
    gram = np.swapaxes(rows, -1, -2) @ rows
    forms = _pinv_quadratic_forms(gram, np.concatenate([rows, x], axis=1))
    leverage_max = forms[:, :-1].max(axis=1)
    return forms[:, -1] <= leverage_max * (1.0 + HULL_RTOL)


def weighted_average(values: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """Eq. 2.26: Σ w_i q_i / Σ w_i along the last axis (padded rows carry weight 0)."""
    return (weights * values).sum(axis=-1) / weights.sum(axis=-1)


def local_regression(neighbours: np.ndarray, values: np.ndarray, weights: np.ndarray,
                     query: np.ndarray, fit: str = "minnorm", ridge: float = 0.0) -> np.ndarray:
    """Locally weighted linear regression with an intercept, evaluated at each query.

    Weighted least squares: minimise Σ w_i (β₀ + βᵀ(K_i − x) − q_i)², i.e. rows scaled by √w_i,
    so the prediction at the query is β₀. With c_i = K_i − x, weighted means c̄ and q̄, and the
    weighted scatter S = Σ w_i (c_i − c̄)(c_i − c̄)ᵀ, the slopes are β = S⁺ Σ w_i (c_i − c̄)(q_i − q̄)
    and β₀ = q̄ − βᵀc̄.

    Where the neighbours do not span the space (collinear or repeated lattice states) the
    pseudo-inverse leaves the intercept free and gives the slopes the minimum norm (no ridge):
    the limit of a vanishing ridge on the slopes alone, which reproduces constant data exactly
    and does not depend on where the field's origin lies. Whether they span it is decided on
    the whole design [K − x, 1] (rows scaled by √w), as a least-squares solver decides its
    rank: a direction of S counts only if its eigenvalue exceeds :data:`RANK_RTOL` times the
    trace of the design's Gram matrix, Σ w_i (1 + |c_i|²). Relative to S alone, the rounding
    noise of a neighbourhood of identical states (S = 0 exactly, ~1e-31 in floating point)
    would pass for a direction and give it an arbitrary slope.

    Args:
        neighbours: (m, k, d) neighbour states (padded rows must have weight 0).
        values: (m, k) their Q-values.
        weights: (m, k) kernel weights.
        query: (m, d) the query states.
        fit: ``"minnorm"`` (above), ``"lstsq"`` (``numpy.linalg.lstsq`` on the field-coordinate
            design [K 1] scaled by √w: the minimum norm over slopes and intercept together) or
            ``"ridge"`` (slopes (S + ridge · I)⁻¹ Σ w_i (c_i − c̄)(q_i − q̄)).
        ridge: the ridge of ``fit="ridge"``.

    Returns:
        (m,) predictions.
    """
    if fit == "lstsq":
        return np.array([_lstsq_fit(k, q, w, x)
                         for k, q, w, x in zip(neighbours, values, weights, query, strict=True)])
    c = neighbours - query[:, None]
    share = weights / weights.sum(axis=1)[:, None]
    c_mean = (share[:, None] @ c)[:, 0]
    q_mean = (share * values).sum(axis=1)
    dc = c - c_mean[:, None]
    wdc = np.swapaxes(dc * weights[..., None], 1, 2)
    scatter = wdc @ dc
    if fit == "ridge":
        scatter = scatter + ridge * np.eye(c.shape[-1])
    eigval, eigvec = np.linalg.eigh(scatter)
    design = (weights * (1.0 + np.square(c).sum(axis=-1))).sum(axis=1)
    keep = eigval > RANK_RTOL * np.maximum(eigval[..., -1], design)[:, None]
    inv = np.where(keep, 1.0 / np.where(keep, eigval, 1.0), 0.0)
    rhs = np.swapaxes(eigvec, -1, -2) @ (wdc @ (values - q_mean[:, None])[..., None])
    beta = eigvec @ (inv[..., None] * rhs)
    return q_mean - (beta[..., 0] * c_mean).sum(axis=1)


def _lstsq_fit(neighbours, values, weights, x) -> float:
    """``lwr_fit="lstsq"`` for one neighbourhood (padded rows have weight 0 and drop out)."""
    sw = np.sqrt(weights)
    design = np.column_stack([neighbours, np.ones(len(neighbours))]) * sw[:, None]
    rcond = np.finfo(float).eps * max(design.shape)
    beta = np.linalg.lstsq(design, values * sw, rcond=rcond)[0]
    return float(np.append(x, 1.0) @ beta)


def learning_rule(q_t, reward, discount, q_next, alpha):
    """Algorithm 2's rule, written once: the new sample's value from the prediction ``q_t``.

    q_new = q_t + α(r + discount · q_next − q_t). The reference calls it as it stands;
    :func:`hrl.core.kernels.train` calls it compiled.
    """
    return q_t + alpha * (reward + discount * q_next - q_t)


def neighbour_rule(q_i, w_i, q_new, alpha):
    """Algorithm 2's rule for a neighbour i used for q_t: q_i + α w_i (q_new − q_i).

    Scalars or arrays alike; called as :func:`learning_rule` is.
    """
    return q_i + alpha * w_i * (q_new - q_i)
