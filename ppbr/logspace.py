"""Boltzmann policies and Bayes updates in log space, with β = inf as its own exact path.

Every function accepts β in [0, inf]. Finite β works on β·v − logsumexp(β·v), so β = 1e6 gives
no overflow; β = inf takes the limit exactly: the uniform distribution over the argmax set,
found with a tolerance relative to the value scale.
"""

from __future__ import annotations

import math

import numpy as np

from ppbr.errors import BetaError

ATOL = 1e-9  # argmax tolerance per unit of value scale (SPEC section 1)


def check_beta(beta: float, name: str = "beta") -> float:
    """β as a float in [0, inf]; BetaError for NaN, negative or non-numbers."""
    try:
        value = float(beta)
    except (TypeError, ValueError):
        raise BetaError(f"{name} must be a number in [0, inf], got {beta!r}") from None
    if math.isnan(value) or value < 0:
        raise BetaError(f"{name} must be in [0, inf], got {beta!r}")
    return value


def tolerance(values: np.ndarray, axis: int = -1, atol: float = ATOL) -> np.ndarray:
    """atol · max(1, max |v|) over the finite entries along `axis` (keepdims)."""
    finite = np.where(np.isfinite(values), np.abs(values), 0.0)
    return atol * np.maximum(1.0, finite.max(axis=axis, keepdims=True))


def argmax_mask(values: np.ndarray, axis: int = -1, atol: float = ATOL) -> np.ndarray:
    """Bool mask of the entries within the tolerance of the maximum along `axis`.

    `-inf` entries (infeasible) are never in the set; each slice needs a finite entry.
    """
    best = values.max(axis=axis, keepdims=True)
    return np.isfinite(values) & (values >= best - tolerance(values, axis, atol))


def softmax(values: np.ndarray, beta: float, axis: int = -1, atol: float = ATOL) -> np.ndarray:
    """π ∝ exp(β v) over the finite entries of `values` along `axis`; `-inf` entries get 0.

    β = 0: uniform over finite entries; β = inf: uniform over the argmax set.
    """
    beta = check_beta(beta)
    values = np.asarray(values, dtype=float)
    if beta == 0.0:
        weights = np.isfinite(values).astype(float)
    elif beta == math.inf:
        weights = argmax_mask(values, axis, atol).astype(float)
    else:
        # Shift by the slice maximum (finite by construction): exp never overflows, and
        # -inf − finite = -inf gives exp = 0 without a warning.
        z = beta * (values - values.max(axis=axis, keepdims=True))
        weights = np.exp(z)
    return weights / weights.sum(axis=axis, keepdims=True)


def log_prior(prior: np.ndarray) -> np.ndarray:
    """log b with log 0 = -inf, without a divide-by-zero warning."""
    out = np.full(prior.shape, -math.inf)
    positive = prior > 0
    out[positive] = np.log(prior[positive])
    return out


def _normalise_log(log_weights: np.ndarray, axis: int) -> np.ndarray:
    """exp(w − logsumexp(w)) along `axis`; each slice needs a finite entry."""
    best = log_weights.max(axis=axis, keepdims=True)
    weights = np.exp(log_weights - best)
    return weights / weights.sum(axis=axis, keepdims=True)


def boltzmann_posterior(
    prior: np.ndarray, values: np.ndarray, beta: float, atol: float = ATOL
) -> np.ndarray:
    """b+(θ | a) ∝ b(θ) π(a | θ) with π(a | θ) ∝ exp(β v[θ, a]); returns (n_a, n_θ).

    `values` is (n_θ, n_a) and finite. At β = inf this is the limit of the finite update:
    weights b(θ)/|A*(θ)| on the goals of least regret max v[θ] − v[θ, a] among those with
    b(θ) > 0 (regret 0 is Lemma 2; positive least regret is an off-model observation).
    """
    beta = check_beta(beta)
    prior = np.asarray(prior, dtype=float)
    values = np.asarray(values, dtype=float)
    n_a = values.shape[1]
    if beta == 0.0:
        return np.tile(prior, (n_a, 1))
    if beta == math.inf:
        return _limit_posterior(prior, values, atol)
    z = beta * (values - values.max(axis=1, keepdims=True))
    # log π(a|θ) = z − logsumexp_a z: exact in log space, stable at β = 1e6.
    log_lik = (z - np.log(np.exp(z).sum(axis=1, keepdims=True))).T  # (n_a, n_θ)
    # Shift each action's log-likelihoods by their max over θ before adding log b: at β = 1e6
    # they are ~ -1e6, where adding log b would lose ~1e-10 to rounding.
    support = prior[None, :] > 0
    log_lik = log_lik - np.where(support, log_lik, -math.inf).max(axis=1, keepdims=True)
    return _normalise_log(log_prior(prior)[None, :] + log_lik, axis=1)


def regret(values: np.ndarray, atol: float = ATOL) -> np.ndarray:
    """max_a v[θ] − v[θ, a] per row of a (goals, actions) table, with values inside the
    argmax tolerance set to 0."""
    if np.ndim(values) != 2:
        raise ValueError(f"regret needs a (goals, actions) table, got shape {np.shape(values)}")
    gap = values.max(axis=1, keepdims=True) - values
    return np.where(argmax_mask(values, axis=1, atol=atol), 0.0, gap)


def least_regret_mask(prior: np.ndarray, values: np.ndarray, atol: float = ATOL) -> np.ndarray:
    """(n_a, n_θ) bool: for each a, the goals in supp(b) whose regret of a is least."""
    r = regret(values, atol).T  # (n_a, n_θ)
    r = np.where(prior[None, :] > 0, r, math.inf)
    scale = atol * max(1.0, float(np.abs(values).max()))
    return r <= r.min(axis=1, keepdims=True) + scale


def off_model_mask(prior: np.ndarray, values: np.ndarray, atol: float = ATOL) -> np.ndarray:
    """(n_a,) bool: a is optimal for no goal with b(θ) > 0 (exponentially unlikely at β=inf)."""
    optimal = argmax_mask(values, axis=1, atol=atol).T  # (n_a, n_θ)
    return ~np.any(optimal & (prior[None, :] > 0), axis=1)


def _limit_posterior(prior: np.ndarray, values: np.ndarray, atol: float) -> np.ndarray:
    n_star = argmax_mask(values, axis=1, atol=atol).sum(axis=1)  # |A*(θ)| >= 1
    mask = least_regret_mask(prior, values, atol)
    weights = np.where(mask, (prior / n_star)[None, :], 0.0)
    # A subnormal b(θ) loses its digits when divided by |A*(θ)|, down to 0 (5e-324 / 2 == 0.0),
    # and a row whose least-regret goals all underflow would be 0/0: those rows, and only
    # those (the others keep the exact linear weights), are weighed in log space.
    subnormal = (prior > 0) & (prior < np.finfo(float).tiny)
    rows = np.any(mask & subnormal[None, :], axis=1)
    if np.any(rows):
        log_weights = np.where(mask[rows], (log_prior(prior) - np.log(n_star))[None, :], -math.inf)
        weights[rows] = _normalise_log(log_weights, axis=1)
    return weights / weights.sum(axis=1, keepdims=True)
