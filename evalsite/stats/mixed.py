"""A linear mixed model with two crossed random intercepts (rater and sentence), fitted by REML.

statsmodels' MixedLM fits crossed effects only as variance components of one all-embracing
group, with dense designs: 40 s for 10,000 ratings, and out of memory long before a million.
This is the same model, profiled as in lme4 (Bates et al. 2015): for relative standard deviations
theta = (theta_rater, theta_sentence) the penalised least-squares system is solved in closed form,
and the REML deviance is minimised over theta alone. The rater block of that system is diagonal, so
it is eliminated first and only (sentences + fixed effects) unknowns remain: O(n) per evaluation.
Tested against statsmodels on data small enough for it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize


@dataclass
class CrossedFit:
    beta: np.ndarray  # (p,) fixed effects
    cov_beta: np.ndarray  # (p, p)
    sigma2: float  # residual variance
    var_rater: float
    var_sentence: float
    deviance: float  # REML criterion at the optimum


def _solve(theta, yty: float, n_sentences: int, cache: tuple):
    """The penalised least-squares solution for one theta: log|M|, the penalised residual sum of
    squares r2, beta, and the reduced system's Cholesky factor (None if it is not positive definite)."""
    tr, ts = theta
    n_r, n_s, N_rs, ZrX, ZsX, Zry, Zsy, XtX, Xty = cache
    D = tr * tr * n_r + 1.0  # (R,) the diagonal rater block
    B = tr * ts * N_rs  # (R, S)
    Er = tr * ZrX  # (R, p)
    Es = ts * ZsX  # (S, p)
    # [[C, Es], [Es', X'X]] minus the rater block's contribution, eliminated through 1 / D.
    left = np.hstack([B, Er])  # (R, S + p)
    K = np.block([[ts * ts * np.diag(n_s) + np.eye(n_sentences), Es], [Es.T, XtX]])
    K -= left.T @ (left / D[:, None])
    b_r, b_s = tr * Zry, ts * Zsy
    rhs = np.concatenate([b_s, Xty]) - left.T @ (b_r / D)
    try:
        factor = np.linalg.cholesky(K)
    except np.linalg.LinAlgError:
        return None
    z = np.linalg.solve(factor.T, np.linalg.solve(factor, rhs))
    u_s, beta = z[:n_sentences], z[n_sentences:]
    u_r = (b_r - B @ u_s - Er @ beta) / D
    r2 = float(yty - (b_r @ u_r + b_s @ u_s + Xty @ beta))
    log_det = float(np.log(D).sum() + 2 * np.log(np.diag(factor)).sum())
    return log_det, max(r2, 1e-300), beta, factor


def fit_crossed(y: np.ndarray, X: np.ndarray, rater: np.ndarray, sentence: np.ndarray) -> CrossedFit:
    """REML fit of ``y = X beta + u_rater + u_sentence + e``.

    Parameters
    ----------
    y : ndarray of shape (n,)
    X : ndarray of shape (n, p)
        Fixed-effect design (e.g. one column per system, no intercept).
    rater, sentence : ndarray of shape (n,), int
        Level codes 0..R-1 and 0..S-1.
    """
    y, X = np.asarray(y, float), np.asarray(X, float)
    rater, sentence = np.asarray(rater, int), np.asarray(sentence, int)
    n, p = X.shape
    n_raters, n_sentences = int(rater.max()) + 1, int(sentence.max()) + 1
    n_r = np.bincount(rater, minlength=n_raters).astype(float)
    n_s = np.bincount(sentence, minlength=n_sentences).astype(float)
    N_rs = np.zeros((n_raters, n_sentences))
    N_rs += np.bincount(rater * n_sentences + sentence, minlength=n_raters * n_sentences).reshape(N_rs.shape)
    ZrX = np.zeros((n_raters, p))
    ZrX += np.stack([np.bincount(rater, X[:, c], n_raters) for c in range(X.shape[1])], axis=1)
    ZsX = np.zeros((n_sentences, p))
    ZsX += np.stack([np.bincount(sentence, X[:, c], n_sentences) for c in range(X.shape[1])], axis=1)
    cache = (
        n_r, n_s, N_rs, ZrX, ZsX,
        np.bincount(rater, y, n_raters), np.bincount(sentence, y, n_sentences), X.T @ X, X.T @ y,
    )  # fmt: skip

    yty = float(y @ y)

    def deviance(theta):
        solved = _solve(theta, yty, n_sentences, cache)
        if solved is None:
            return np.inf
        log_det, r2, *_ = solved
        return log_det + (n - p) * (1 + np.log(2 * np.pi * r2 / (n - p)))

    best = None
    for start in ([0.5, 0.5], [0.1, 1.0], [1.0, 0.1]):
        result = optimize.minimize(deviance, start, method="L-BFGS-B", bounds=[(0, 20), (0, 20)])
        if best is None or result.fun < best.fun:
            best = result
    _, r2, beta, factor = _solve(best.x, yty, n_sentences, cache)
    sigma2 = r2 / (n - p)
    # The fixed-effect block of the full system's inverse equals that of the reduced system's.
    inverse = np.linalg.inv(factor @ factor.T)[n_sentences:, n_sentences:]
    return CrossedFit(
        beta=beta,
        cov_beta=sigma2 * inverse,
        sigma2=float(sigma2),
        var_rater=float(sigma2 * best.x[0] ** 2),
        var_sentence=float(sigma2 * best.x[1] ** 2),
        deviance=float(best.fun),
    )
