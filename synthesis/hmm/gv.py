"""Parameter generation considering global variance (Toda and Tokuda 2007, as HTS does it).

MLPG's trajectory is the mean of the model, and a mean of many frames is smoother than any one
recording of them: the lips part less, the brows travel less. The global variance (GV) of an
utterance, v_d = (1/N) sum_t (c_td - mean_d)^2 over its N speech frames (pauses left out, as HTS
does) per static dimension d, is modelled per emotion, and generation maximises, for each
dimension,

    F(c) = (1 / 2T) log N(W c; mu, Sigma) + w log N(log v(c); m, s^2),

the HMM's likelihood normalised per observation (its 2T rows of statics and deltas) plus the
GV's, weighted as Toda and Tokuda do (w = 1 there; ``DEFAULT_GV_WEIGHT`` here). The GV is
modelled in the log domain so that CAT's interpolation and extrapolation of it
(``GlobalVariance.log_mean``) can never give a negative variance; its mean is a CAT mean like the
states' (cluster means weighted by lambda).

The optimum is found by Gauss-Newton from MLPG's trajectory scaled to the target variance (HTS's
starting point): the Hessian of the HMM term is MLPG's banded matrix, and the GV term adds a rank-one
piece, so each step costs two banded solves through the Sherman-Morrison identity.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg.lapack import dpbtrf, dpbtrs

from synthesis.hmm.mlpg import DELTA, mlpg, mlpg_system, stacked_bands, with_dynamics

# The smallest spread of an utterance's log GV across utterances of one emotion: a corpus of a
# sentence or two per emotion has no spread to measure, and a zero would let GV dominate without end.
LOG_GV_VARIANCE_FLOOR = 1e-2
# Gauss-Newton steps: each cuts the distance to the optimum about fourfold; after six a trajectory in
# mode standard deviations is within about 1e-4 of it, far below anything a frame shows.
GV_ITERATIONS = 6
# The GV term's weight against the per-observation HMM term. Toda and Tokuda's 1 leaves the
# variance of this project's voices 5-40% short of the target in their least certain dimensions
# (pose, in sentences of 2-10 s); 30 brings every modelled dimension within 3% (measured on the
# default voice and the test suite's small voice).
DEFAULT_GV_WEIGHT = 30.0
# A dimension whose utterance GV varies across one emotion's sentences by more than this in log
# (a factor of e, one standard deviation) has no typical variance to aim for: its motion comes in
# sporadic events, as blinks do, and raising an HMM's average of them would make the lids flutter.
MAX_MODELLED_LOG_SPREAD = 1.0


def global_variance(static: np.ndarray, frames: np.ndarray | None = None) -> np.ndarray:
    """Per-dimension variance over time of a trajectory.

    Parameters
    ----------
    static : ndarray of shape (T, D)
    frames : ndarray of shape (T,) of bool, optional
        The frames it is taken over (HTS leaves pauses out: see ``speech_frames``); default all.

    Returns
    -------
    ndarray of shape (D,)
    """
    static = np.asarray(static, float)
    if frames is not None and np.any(frames):
        static = static[np.asarray(frames, bool)]
    return np.var(static, axis=0)


def speech_frames(phone_frames: list[int], pauses: list[bool]) -> np.ndarray:
    """Which model frames of an utterance are speech, not pause: ndarray (T,) of bool.

    The GV is taken over them alone, as HTS does (its GV_OFF_CONTEXT): the rest between and
    around phrases is not articulation, and a variance that counted it could be met by
    exaggerating the difference between rest and speech rather than the speech's own motion.

    Parameters
    ----------
    phone_frames : list of int
        Frames of each phone.
    pauses : list of bool
        Whether each phone is a pause.
    """
    return np.repeat(~np.asarray(pauses, bool), np.asarray(phone_frames, int))


@dataclass
class GlobalVariance:
    """CAT model of the log GV of one stream.

    Attributes
    ----------
    cluster_log_means : ndarray of shape (n_clusters, D)
        The log GV's mean is ``lambda @ cluster_log_means`` (eq. 11, as for state means).
    log_variances : ndarray of shape (D,)
        Spread of the log GV across utterances of one emotion (pooled, floored).
    whole_utterance : ndarray of shape (D,) of bool, optional
        The dimensions whose GV is taken over every frame, pauses included (the head's pose: a
        head sways through a pause as through speech, where the lips rest); the others over the
        speech frames only. None: every dimension over the speech frames (voices before it).
    """

    cluster_log_means: np.ndarray
    log_variances: np.ndarray
    whole_utterance: np.ndarray | None = None

    @property
    def modelled(self) -> np.ndarray:
        """Which dimensions generation holds to their GV: ndarray (D,) of bool (those whose GV is
        consistent across sentences, ``MAX_MODELLED_LOG_SPREAD``)."""
        return self.log_variances <= MAX_MODELLED_LOG_SPREAD

    @classmethod
    def fit(
        cls,
        trajectories: list[np.ndarray],
        emotions: np.ndarray,
        weights: np.ndarray,
        frames: list[np.ndarray] | None = None,
    ) -> GlobalVariance:
        """Estimate from training trajectories.

        Parameters
        ----------
        trajectories : list of ndarray of shape (T_u, D)
            The static features of each training utterance.
        emotions : ndarray of shape (U,), int
            Each utterance's emotion.
        weights : ndarray of shape (n_emotions, n_clusters)
            The stream's CAT weights per emotion (``CATStream.weights_``, bias first).
        frames : list of ndarray of shape (T_u,) of bool, optional
            The frames of each utterance its GV is taken over (``speech_frames``); default all.

        The cluster means solve ``weights[e] @ M = mean log GV of emotion e`` for every emotion with
        data (minimum norm: the system has one cluster more than emotions), so each emotion
        reproduces its own mean exactly and any lambda combines them as it combines the states.
        """
        frames = frames if frames is not None else [None] * len(trajectories)
        variances = np.stack([global_variance(t, f) for t, f in zip(trajectories, frames, strict=True)])
        log_gv = np.log(np.maximum(variances, 1e-12))  # (U, D)
        emotions = np.asarray(emotions, int)
        present = np.unique(emotions)
        per_emotion = np.stack([log_gv[emotions == e].mean(0) for e in present])  # (E', D)
        cluster_log_means = np.linalg.lstsq(weights[present], per_emotion, rcond=None)[0]  # (K, D)
        residual = log_gv - per_emotion[np.searchsorted(present, emotions)]
        dof = max(len(log_gv) - len(present), 1)
        log_variances = np.maximum((residual**2).sum(0) / dof, LOG_GV_VARIANCE_FLOOR)
        return cls(cluster_log_means, log_variances)

    def log_mean(self, lam: np.ndarray) -> np.ndarray:
        """The target log GV for CAT weights ``lam`` (shape (n_clusters,)): ndarray (D,)."""
        return np.asarray(lam, float) @ self.cluster_log_means


def gv_objective(
    static: np.ndarray,
    means: np.ndarray,
    variances: np.ndarray,
    log_gv_mean: np.ndarray,
    log_gv_variance: np.ndarray,
    gv_weight: float = DEFAULT_GV_WEIGHT,
    windows=DELTA,
    gv_frames: np.ndarray | None = None,
) -> float:
    """F(c) of the module's docstring, summed over dimensions (to maximise), by direct evaluation
    (dense delta operator): the reference that :func:`mlpg_gv` is tested against.

    Parameters
    ----------
    static : ndarray of shape (T, D)
    means, variances : ndarray of shape (T, (1 + W) * D)
    log_gv_mean, log_gv_variance : ndarray of shape (D,)
    gv_frames : ndarray of shape (T,) of bool, optional
        The frames the GV is taken over; default all.
    """
    static = np.asarray(static, float)
    frames, dims = static.shape
    observed = with_dynamics(static, windows)
    precision = 1.0 / np.asarray(variances, float)
    precision[[0, -1], dims:] = 0.0  # the windows' edge rows are absent, as in MLPG
    hmm = -0.5 * np.sum((observed - means) ** 2 * precision)
    log_v = np.log(global_variance(static, gv_frames))
    gv = -0.5 * np.sum((log_v - log_gv_mean) ** 2 / log_gv_variance)
    return float(hmm / (2 * frames) + gv_weight * gv)


def mlpg_gv(
    means: np.ndarray,
    variances: np.ndarray,
    log_gv_mean: np.ndarray,
    log_gv_variance: np.ndarray,
    gv_weight: float = DEFAULT_GV_WEIGHT,
    iterations: int = GV_ITERATIONS,
    modelled: np.ndarray | None = None,
    windows=DELTA,
    gv_frames: np.ndarray | None = None,
    start: np.ndarray | None = None,
) -> np.ndarray:
    """The trajectory maximising MLPG's likelihood together with the GV's.

    Parameters
    ----------
    means, variances : ndarray of shape (T, (1 + W) * D)
        As :func:`synthesis.hmm.mlpg.mlpg`.
    log_gv_mean, log_gv_variance : ndarray of shape (D,)
        The GV model's target (``GlobalVariance.log_mean``) and spread.
    gv_weight : float
        Weight of the GV term against the per-observation HMM term (``DEFAULT_GV_WEIGHT``).
    iterations : int
        Most Gauss-Newton steps per dimension (each ends early once F stops rising).
    modelled : ndarray of shape (D,) of bool, optional
        The dimensions to hold to their GV (``GlobalVariance.modelled``); the others keep MLPG's
        trajectory. Default: all.
    gv_frames : ndarray of shape (T,) of bool, optional
        The frames the GV is taken over (``speech_frames``); default all.
    start : ndarray of shape (T, D), optional
        Plain MLPG's trajectory of the same input, when the caller has it already.

    Returns
    -------
    ndarray of shape (T, D)
    """
    start = mlpg(means, variances, windows) if start is None else np.asarray(start, float)
    frames = len(start)
    if frames < 3:
        return start
    bands, rhs = mlpg_system(means, variances, windows)  # (D, 3, T), (T, D)
    scale = 1.0 / (2 * frames)
    spread = np.asarray(log_gv_variance, float) / gv_weight
    which = np.ones(start.shape[1], bool) if modelled is None else np.asarray(modelled, bool)
    mask = np.ones(frames, bool) if gv_frames is None or not np.any(gv_frames) else np.asarray(gv_frames, bool)
    if len(mask) != frames:
        raise ValueError(f"gv_frames has {len(mask)} frames, the trajectory {frames}")
    out = start.copy()
    if which.any() and mask.sum() >= 2:
        target = np.asarray(log_gv_mean, float)[which]
        c = _optimise(
            start[:, which].T.copy(),
            bands[which] * scale,
            rhs[:, which].T * scale,
            target,
            spread[which],
            iterations,
            mask,
        )
        out[:, which] = c.T
    return out


def _band_product(bands: np.ndarray, c: np.ndarray) -> np.ndarray:
    """A c for every dimension at once: ``bands`` (D, 3, T) in upper band storage, ``c`` (D, T)."""
    diag, upper1, upper2 = bands[:, 2], bands[:, 1, 1:], bands[:, 0, 2:]
    out = diag * c
    out[:, :-1] += upper1 * c[:, 1:]
    out[:, 1:] += upper1 * c[:, :-1]
    out[:, :-2] += upper2 * c[:, 2:]
    out[:, 2:] += upper2 * c[:, :-2]
    return out


def _optimise(
    start: np.ndarray,
    bands: np.ndarray,
    rhs: np.ndarray,
    target: np.ndarray,
    spread: np.ndarray,
    iterations: int,
    mask: np.ndarray,
) -> np.ndarray:
    """Maximise -1/2 c'Ac + b'c - (log v(c) - target)^2 / (2 spread) in every dimension.

    All dimensions step together (they are independent); each keeps its own line-search rate and
    stops on its own once its objective no longer rises. Arrays are dimension-major, so that the
    dimensions' trajectories lie end to end for LAPACK.

    Parameters
    ----------
    start : ndarray (D, T)
    bands : ndarray (D, 3, T)
        A per dimension, in LAPACK's upper band storage.
    rhs : ndarray (D, T)
        b per dimension.
    target, spread : ndarray (D,)
    mask : ndarray (T,) of bool
        The frames v(c) is taken over (at least two).

    Returns
    -------
    ndarray (D, T)
    """
    dims, frames = start.shape
    weight = mask.astype(float)
    counted = float(weight.sum())

    def centre(c):  # deviations from the counted frames' mean, zero on the others
        return (c - (c @ weight / counted)[:, None]) * weight

    # Every dimension's banded Cholesky factor at once: the systems laid end to end (mlpg does the same).
    factor, info = dpbtrf(stacked_bands(bands), lower=0)
    if info != 0:
        raise np.linalg.LinAlgError(f"MLPG system of dimension {(info - 1) // frames} is not positive definite")

    def value(c):
        log_v = np.log(np.maximum(np.sum(centre(c) ** 2, 1) / counted, 1e-300))
        return -0.5 * np.sum(c * _band_product(bands, c), 1) + np.sum(rhs * c, 1) - (log_v - target) ** 2 / (2 * spread)

    # HTS's start: MLPG's trajectory scaled about its mean to the target variance, on the counted
    # frames (where that is better than MLPG's own).
    deviation = centre(start)
    variance = np.sum(deviation**2, 1) / counted
    flat = variance <= 1e-300
    gain_of_scale = np.sqrt(np.exp(target) / np.where(flat, 1.0, variance))
    c = np.where(flat[:, None], start, start + deviation * (gain_of_scale - 1)[:, None])
    best, plain = value(c), value(start)
    worse = plain > best
    c[worse], best[worse] = start[worse], plain[worse]
    active = ~flat
    root = np.sqrt(spread)
    for _ in range(iterations):
        if not active.any():
            break
        centred = centre(c)
        v = np.sum(centred**2, 1) / counted
        residual = (np.log(v) - target) / root
        jacobian = (2.0 / counted) * centred / (v * root)[:, None]  # d residual / dc (D, T), 0 off the mask
        gradient = rhs - _band_product(bands, c) - residual[:, None] * jacobian  # of the objective (to rise)
        # Gauss-Newton: (A + j j') step = gradient, by Sherman-Morrison on A's Cholesky factor.
        solved, _ = dpbtrs(factor, np.stack([gradient.ravel(), jacobian.ravel()], axis=1), lower=0)
        a_g, a_j = solved[:, 0].reshape(dims, frames), solved[:, 1].reshape(dims, frames)
        along = np.sum(jacobian * a_g, 1) / (1.0 + np.sum(jacobian * a_j, 1))
        step = np.where(active[:, None], a_g - a_j * along[:, None], 0.0)
        rate = np.ones(dims)
        pending = active.copy()
        accepted = np.zeros(dims, bool)
        trial_value = best.copy()
        while pending.any():
            trial = c + rate[:, None] * step
            candidate = value(trial)
            rising = pending & (candidate >= best)
            trial_value[rising] = candidate[rising]
            c[rising] = trial[rising]
            accepted |= rising
            pending &= ~rising
            rate[pending] *= 0.5
            pending &= rate > 1e-4
        gain = trial_value - best
        best = np.where(accepted, trial_value, best)
        active &= accepted & (gain > 1e-10 * np.maximum(np.abs(best), 1.0))
    return c
