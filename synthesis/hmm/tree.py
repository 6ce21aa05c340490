"""Decision-tree clustering of context-dependent Gaussians (as in HTS), on sufficient statistics.

A tree splits a set of segments (context-dependent state occurrences) by yes/no questions about
their contexts, greedily choosing the question with the largest gain in log-likelihood under
diagonal Gaussians, and stops by the minimum description length criterion or when a leaf would
fall below a minimum occupancy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Stats:
    """Per-segment sufficient statistics: occupancy n (S,), first moments (S, D), second (S, D)."""

    n: np.ndarray
    s1: np.ndarray
    s2: np.ndarray


@dataclass
class Tree:
    """A binary tree stored as arrays: ``question[i]`` (-1 at leaves), ``yes[i]``, ``no[i]``,
    ``leaf[i]`` (the leaf number at leaves, -1 inside)."""

    question: np.ndarray
    yes: np.ndarray
    no: np.ndarray
    leaf: np.ndarray

    @property
    def n_leaves(self) -> int:
        return int(self.leaf.max()) + 1

    def leaves_of(self, answers: np.ndarray) -> np.ndarray:
        """Leaf number of each context: ``answers`` of shape (n, n_questions) bool -> (n,) int."""
        question, yes, no, depth = self._routing()
        rows = np.arange(len(answers))
        node = np.zeros(len(answers), int)
        # Every context moves one level per step, those at a leaf in place: ``depth`` steps of four
        # whole-array operations, a third of the time of sorting out the contexts still moving at
        # each level (a sentence's 100 phones, for each state and cluster of every stream).
        for _ in range(depth):
            node = np.where(answers[rows, question[node]], yes[node], no[node])
        return self.leaf[node]

    def _routing(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, int]:
        """The tree with its leaves made fixed points (question 0, both branches to themselves)
        and its depth; computed once."""
        cached = self.__dict__.get("_routing_cache")
        if cached is None:
            at_leaf = self.question < 0
            index = np.arange(len(self.question))
            question = np.where(at_leaf, 0, self.question)
            yes, no = np.where(at_leaf, index, self.yes), np.where(at_leaf, index, self.no)
            depth, level = 0, np.array([0])
            while True:
                level = level[~at_leaf[level]]
                if not len(level):
                    break
                depth += 1
                level = np.concatenate([self.yes[level], self.no[level]])
            cached = self.__dict__["_routing_cache"] = (question, yes, no, depth)
        return cached

    def as_arrays(self, prefix: str) -> dict[str, np.ndarray]:
        return {
            f"{prefix}_question": self.question,
            f"{prefix}_yes": self.yes,
            f"{prefix}_no": self.no,
            f"{prefix}_leaf": self.leaf,
        }

    @classmethod
    def from_arrays(cls, arrays: dict, prefix: str) -> Tree:
        return cls(*(arrays[f"{prefix}_{k}"].astype(int) for k in ("question", "yes", "no", "leaf")))


def _log_likelihood(n: np.ndarray, s1: np.ndarray, s2: np.ndarray, floor: np.ndarray) -> np.ndarray:
    """Maximised Gaussian log-likelihood (up to constants) of groups: -n/2 sum_d log var_d."""
    n = np.maximum(n, 1e-12)
    var = np.maximum(s2 / n[..., None] - (s1 / n[..., None]) ** 2, floor)
    return -0.5 * n * np.sum(np.log(var), axis=-1)


def grow_tree(
    stats: Stats,
    answers: np.ndarray,
    *,
    mdl_factor: float = 1.0,
    min_occupancy: float = 10.0,
    variance_floor: np.ndarray | None = None,
    max_leaves: int = 512,
) -> tuple[Tree, np.ndarray]:
    """Grow a tree over segments.

    Parameters
    ----------
    stats : Stats
        Sufficient statistics of the S segments.
    answers : ndarray of shape (S, Q), bool
        Each segment's answer to each question.
    mdl_factor : float
        A split must gain more than ``mdl_factor * D * log(N)`` (MDL: D means and D variances per
        new leaf, half a log N each).
    min_occupancy : float
        Neither child may have less occupancy than this.

    Returns
    -------
    tree : Tree
    leaf_of_segment : ndarray of shape (S,), int
    """
    n_total = float(stats.n.sum())
    dims = stats.s1.shape[1]
    floor = variance_floor if variance_floor is not None else np.full(dims, 1e-6)
    threshold = mdl_factor * dims * np.log(max(n_total, 2.0))
    answers_f = answers.astype(float)

    def best_split(segments: np.ndarray) -> tuple[float, int] | None:
        """The best question for a leaf of these segments and its gain, if it beats the threshold."""
        n, s1, s2 = stats.n[segments], stats.s1[segments], stats.s2[segments]
        a = answers_f[segments]  # (s, Q)
        yes_n, yes_s1, yes_s2 = a.T @ n, a.T @ s1, a.T @ s2  # (Q,), (Q, D), (Q, D)
        tot_n, tot_s1, tot_s2 = n.sum(), s1.sum(0), s2.sum(0)
        no_n, no_s1, no_s2 = tot_n - yes_n, tot_s1 - yes_s1, tot_s2 - yes_s2
        valid = (yes_n >= min_occupancy) & (no_n >= min_occupancy)
        if not valid.any():
            return None
        parent = _log_likelihood(np.array(tot_n), tot_s1, tot_s2, floor)
        gain = _log_likelihood(yes_n, yes_s1, yes_s2, floor) + _log_likelihood(no_n, no_s1, no_s2, floor) - parent
        gain[~valid] = -np.inf
        q = int(np.argmax(gain))
        return (float(gain[q]), q) if gain[q] > threshold else None

    nodes = [{"segments": np.arange(len(stats.n)), "question": -1, "yes": -1, "no": -1}]
    # Each open leaf's best split, found once when the leaf is made: a split changes only the two
    # leaves it makes, so the others' best questions stand (the tree grows in O(leaves), not O(leaves^2)).
    candidates = {0: best_split(nodes[0]["segments"])}
    n_leaves = 1
    while n_leaves < max_leaves:
        splittable = {node: found for node, found in candidates.items() if found is not None}
        if not splittable:
            break
        node_id = max(splittable, key=lambda node: splittable[node][0])
        _, q = splittable[node_id]
        del candidates[node_id]
        seg = nodes[node_id]["segments"]
        take = answers[seg, q]
        nodes[node_id].update(question=q, yes=len(nodes), no=len(nodes) + 1)
        for child in (seg[take], seg[~take]):
            candidates[len(nodes)] = best_split(child)
            nodes.append({"segments": child, "question": -1, "yes": -1, "no": -1})
        n_leaves += 1
    leaf = np.full(len(nodes), -1)
    leaf_of_segment = np.zeros(len(stats.n), int)
    count = 0
    for i, node in enumerate(nodes):
        if node["question"] < 0:
            leaf[i] = count
            leaf_of_segment[node["segments"]] = count
            count += 1
    tree = Tree(
        np.array([x["question"] for x in nodes]),
        np.array([x["yes"] for x in nodes]),
        np.array([x["no"] for x in nodes]),
        leaf,
    )
    return tree, leaf_of_segment
