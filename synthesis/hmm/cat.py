"""Cluster adaptive training (paper section 4.1).

Every context-dependent state's mean is a weighted sum of cluster means, mu_m = M_m lambda
(eq. 11): a bias cluster (weight 1 always) and one cluster per emotion, each with its own decision
tree per state position. The emotion clusters start from their emotion's data (lambda one-hot);
then weights, means, variances and the emotion trees are re-estimated by maximum likelihood.

All statistics are per *segment* (one state of one phone occurrence): occupancy, first and second
moments of its frames, so training cost follows the number of segments, not of frames.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from synthesis.hmm.tree import Stats, grow_tree


@dataclass
class Segments:
    """The training segments of one stream.

    answers : ndarray (S, Q) bool      context questions
    emotion : ndarray (S,) int         which emotion's data each comes from
    state : ndarray (S,) int           state position (0 .. n_states - 1)
    stats : Stats                      occupancy and moments, D dims
    """

    answers: np.ndarray
    emotion: np.ndarray
    state: np.ndarray
    stats: Stats


@dataclass
class CATStream:
    """A CAT model of one observation stream (AAM parameters, or state durations).

    Parameters
    ----------
    n_states : int
    n_emotions : int
    mdl_factor, min_occupancy : tree-growing stopping criteria
    iterations : int
        Rounds of re-estimating variances, means and weights.
    shared_bias : bool
        Grow the bias trees on the data with each emotion's mean taken out
        (``_without_emotion_means``), so that they model what the emotions share.

    Attributes
    ----------
    trees_ : list (per state) of list (per cluster) of Tree
    means_ : list (per state) of list (per cluster) of ndarray (n_leaves, D)
    variances_ : list (per state) of ndarray (n_bias_leaves, D)
    weights_ : ndarray of shape (n_emotions, 1 + n_emotions)
        lambda per emotion; column 0 is the bias cluster (always 1).
    """

    n_states: int = 5
    n_emotions: int = 6
    mdl_factor: float = 1.0
    min_occupancy: float = 10.0
    iterations: int = 4
    shared_bias: bool = False
    trees_: list = field(default_factory=list)
    means_: list = field(default_factory=list)
    variances_: list = field(default_factory=list)
    weights_: np.ndarray | None = None
    log_likelihood_: list = field(default_factory=list)

    @property
    def n_clusters(self) -> int:
        return 1 + self.n_emotions

    def fit(self, seg: Segments, progress=None) -> CATStream:
        stats = seg.stats
        dims = stats.s1.shape[1]
        total_n = stats.n.sum()
        global_var = np.maximum(stats.s2.sum(0) / total_n - (stats.s1.sum(0) / total_n) ** 2, 1e-12)
        self.floor_ = 1e-3 * global_var
        self.weights_ = np.hstack([np.ones((self.n_emotions, 1)), np.eye(self.n_emotions)])
        self.trees_, self.means_, self.variances_ = [], [], []
        self._leaves = []  # per state: (S_s, n_clusters) leaf index of each segment
        for s in range(self.n_states):
            rows = np.nonzero(seg.state == s)[0]
            sub = Stats(stats.n[rows], stats.s1[rows], stats.s2[rows])
            common = _without_emotion_means(sub, seg.emotion[rows]) if self.shared_bias else sub
            bias_tree, bias_leaf = grow_tree(
                common,
                seg.answers[rows],
                mdl_factor=self.mdl_factor,
                min_occupancy=self.min_occupancy,
                variance_floor=self.floor_,
            )
            trees, leaves, means = [bias_tree], [bias_leaf], [_leaf_means(common, bias_leaf, bias_tree.n_leaves)]
            bias_mean = means[0][bias_leaf]
            for k in range(1, self.n_clusters):
                mine = seg.emotion[rows] == k - 1
                residual = _residual_stats(sub, bias_mean, np.where(mine, 1.0, 0.0))
                tree, _ = grow_tree(
                    _subset(residual, mine),
                    seg.answers[rows][mine],
                    mdl_factor=self.mdl_factor,
                    min_occupancy=self.min_occupancy,
                    variance_floor=self.floor_,
                )
                leaf = tree.leaves_of(seg.answers[rows])
                trees.append(tree)
                leaves.append(leaf)
                means.append(_leaf_means(_subset(residual, mine), leaf[mine], tree.n_leaves))
            self.trees_.append(trees)
            self._leaves.append((rows, np.stack(leaves, axis=1)))
            self.means_.append(means)
            self.variances_.append(np.ones((bias_tree.n_leaves, dims)))
            if progress:
                progress(1)
        for _ in range(self.iterations):
            self._update_variances(seg)
            self._update_means(seg)
            self._update_weights(seg)
            self.log_likelihood_.append(self.log_likelihood(seg))
        return self

    # -------------------------------------------------------------- re-estimation
    def segment_means(self, seg: Segments) -> np.ndarray:
        """mu_m = M_m lambda for every training segment: ndarray (S, D)."""
        out = np.zeros_like(seg.stats.s1)
        for s, (rows, leaves) in enumerate(self._leaves):
            lam = self.weights_[seg.emotion[rows]]  # (S_s, K)
            for k in range(self.n_clusters):
                out[rows] += lam[:, k : k + 1] * self.means_[s][k][leaves[:, k]]
        return out

    def segment_variances(self, seg: Segments) -> np.ndarray:
        out = np.zeros_like(seg.stats.s1)
        for s, (rows, leaves) in enumerate(self._leaves):
            out[rows] = self.variances_[s][leaves[:, 0]]
        return out

    def _update_variances(self, seg: Segments) -> None:
        mu = self.segment_means(seg)
        n, s1, s2 = seg.stats.n, seg.stats.s1, seg.stats.s2
        squared = s2 - 2 * mu * s1 + n[:, None] * mu**2  # sum over frames of (o - mu)^2
        for s, (rows, leaves) in enumerate(self._leaves):
            leaf = leaves[:, 0]
            count = np.bincount(leaf, weights=n[rows], minlength=len(self.variances_[s]))
            total = np.stack(
                [np.bincount(leaf, weights=squared[rows, d], minlength=len(count)) for d in range(s1.shape[1])],
                axis=1,
            )
            self.variances_[s] = np.maximum(total / np.maximum(count, 1e-9)[:, None], self.floor_)

    def _update_means(self, seg: Segments) -> None:
        """Backfitting: each cluster's leaf means given the others, weighted by lambda and precision."""
        n, s1 = seg.stats.n, seg.stats.s1
        for s, (rows, leaves) in enumerate(self._leaves):
            lam = self.weights_[seg.emotion[rows]]
            precision = 1.0 / self.variances_[s][leaves[:, 0]]
            for k in range(self.n_clusters):
                others = np.zeros((len(rows), s1.shape[1]))
                for j in range(self.n_clusters):
                    if j != k:
                        others += lam[:, j : j + 1] * self.means_[s][j][leaves[:, j]]
                residual = s1[rows] - n[rows, None] * others  # sum over frames of (o - others)
                weight = lam[:, k : k + 1] * precision
                num = _scatter(leaves[:, k], weight * residual, len(self.means_[s][k]))
                den = _scatter(leaves[:, k], lam[:, k : k + 1] * weight * n[rows, None], len(self.means_[s][k]))
                keep = den > 1e-12
                self.means_[s][k] = np.where(keep, num / np.where(keep, den, 1), self.means_[s][k])

    def _update_weights(self, seg: Segments) -> None:
        """lambda per emotion by weighted least squares; the bias weight stays 1."""
        n, s1 = seg.stats.n, seg.stats.s1
        k = self.n_clusters
        a = np.zeros((self.n_emotions, k - 1, k - 1))
        b = np.zeros((self.n_emotions, k - 1))
        for s, (rows, leaves) in enumerate(self._leaves):
            precision = 1.0 / self.variances_[s][leaves[:, 0]]
            cluster_means = np.stack([self.means_[s][j][leaves[:, j]] for j in range(k)], axis=1)  # (S, K, D)
            bias = cluster_means[:, 0]
            others = cluster_means[:, 1:]  # (S, K-1, D)
            wm = others * precision[:, None, :]
            contrib_a = np.einsum("skd,sjd,s->skj", wm, others, n[rows])
            contrib_b = np.einsum("skd,sd->sk", wm, s1[rows] - n[rows, None] * bias)
            np.add.at(a, seg.emotion[rows], contrib_a)
            np.add.at(b, seg.emotion[rows], contrib_b)
        for e in range(self.n_emotions):
            ridge = 1e-6 * np.trace(a[e]) / (k - 1) + 1e-12
            self.weights_[e, 1:] = np.linalg.solve(a[e] + ridge * np.eye(k - 1), b[e])

    def log_likelihood(self, seg: Segments) -> float:
        """Total log-likelihood of the training frames (diagonal Gaussians), per frame."""
        mu, var = self.segment_means(seg), self.segment_variances(seg)
        n, s1, s2 = seg.stats.n, seg.stats.s1, seg.stats.s2
        squared = s2 - 2 * mu * s1 + n[:, None] * mu**2
        ll = -0.5 * (np.sum(squared / var) + np.sum(n[:, None] * np.log(2 * np.pi * var)))
        return float(ll / n.sum())

    # -------------------------------------------------------------- prediction
    def predict(self, answers: np.ndarray, state: int, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Means (n, D) by eq. (11) and variances (n, D) for contexts at one state position.

        ``weights`` is the full lambda of shape (1 + n_emotions,), bias first.
        """
        mean = 0.0
        for k in range(self.n_clusters):
            leaf = self.trees_[state][k].leaves_of(answers)
            mean = mean + weights[k] * self.means_[state][k][leaf]
        variance = self.variances_[state][self.trees_[state][0].leaves_of(answers)]
        return mean, variance

    def n_leaves(self) -> int:
        return sum(tree.n_leaves for trees in self.trees_ for tree in trees)

    def asked_questions(self) -> np.ndarray:
        """Indices of the questions some tree of this stream asks, sorted: ndarray of int."""
        asked = [tree.question[tree.question >= 0] for trees in self.trees_ for tree in trees]
        return np.unique(np.concatenate([np.zeros(0, int), *asked]))


def _without_emotion_means(stats: Stats, emotion: np.ndarray) -> Stats:
    """The segments' statistics with each emotion's mean moved onto the overall mean.

    The bias cluster is what the emotions share. In a corpus where each emotion speaks its own
    sentences, a tree grown on the raw data finds questions that tell one emotion's sentences
    from another's and learns the emotions' differences as if the contexts made them: the default
    actor's happy and sad F0 (206 and 155 Hz) came out of the model at 189 and 172 Hz on new
    sentences, the emotion clusters carrying under half the difference. With each emotion's
    offset taken out first, the bias trees split on what the contexts do, and the emotion
    clusters start from the whole offset. (The speech streams are grown so; the face's stream is
    not: on the test suite's corpus of two sentences per emotion it parted the lips at /p b m/.)
    """
    total = stats.n.sum()
    if total <= 0:
        return stats
    overall = stats.s1.sum(0) / total
    shift = np.zeros_like(stats.s1)
    for e in np.unique(emotion):
        mine = emotion == e
        count = stats.n[mine].sum()
        if count > 0:
            shift[mine] = stats.s1[mine].sum(0) / count - overall
    n = stats.n[:, None]
    return Stats(stats.n, stats.s1 - n * shift, stats.s2 - 2 * shift * stats.s1 + n * shift**2)


def _scatter(index: np.ndarray, values: np.ndarray, n: int) -> np.ndarray:
    out = np.zeros((n, values.shape[1]))
    np.add.at(out, index, values)
    return out


def _leaf_means(stats: Stats, leaf: np.ndarray, n_leaves: int) -> np.ndarray:
    count = np.bincount(leaf, weights=stats.n, minlength=n_leaves)
    total = _scatter(leaf, stats.s1, n_leaves)
    return total / np.maximum(count, 1e-9)[:, None]


def _residual_stats(stats: Stats, mean: np.ndarray, keep: np.ndarray) -> Stats:
    """Statistics of o - mean for each segment (mean constant within a segment)."""
    n = stats.n
    s1 = stats.s1 - n[:, None] * mean
    s2 = stats.s2 - 2 * mean * stats.s1 + n[:, None] * mean**2
    return Stats(n * keep, s1 * keep[:, None], s2 * keep[:, None])


def _subset(stats: Stats, mask: np.ndarray) -> Stats:
    return Stats(stats.n[mask], stats.s1[mask], stats.s2[mask])
