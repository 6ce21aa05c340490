"""The analyses say what they cannot estimate: no data, all ties, a system never chosen, a
design in unconnected parts, one rater; each checked against an independent computation."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import optimize, stats

from evalsite.analysis.table import ItemInfo, ResponseTable
from evalsite.tasks import kind_of

FIRST, SECOND, NONE = 0, 1, 2  # preference's canonical answers: first, second, none


def preference_table(votes: dict[tuple[str, str], tuple[int, int, int]]) -> ResponseTable:
    """One item per pair; (first wins, second wins, ties) votes on it, one rater each."""
    pairs = list(votes)
    items = ItemInfo(
        ids=np.arange(len(pairs)),
        first_system=[a for a, _ in pairs],
        second_system=[b for _, b in pairs],
        emotion=["happy"] * len(pairs),
        condition=["video"] * len(pairs),
        sentence=["s1"] * len(pairs),
    )
    item, answer = [], []
    for index, counts in enumerate(votes.values()):
        for code, n in zip((FIRST, SECOND, NONE), counts, strict=True):
            item += [index] * n
            answer += [code] * n
    n = len(answer)
    return ResponseTable(
        kind="preference",
        answers=("first", "second", "none"),
        items=items,
        item=np.array(item, int),
        session=np.arange(n),
        answer=np.array(answer, int),
        swapped=np.zeros(n, bool),
    )


def rank(votes, n_boot=50):
    return kind_of("preference").analyse(preference_table(votes), rng=np.random.default_rng(0), n_boot=n_boot)[
        "ranking"
    ]


def test_no_responses_give_no_ranking():
    ranking = rank({("a", "b"): (0, 0, 0), ("a", "c"): (0, 0, 0), ("b", "c"): (0, 0, 0)})
    assert all(row["log_strength"] is None for row in ranking["systems"])
    assert ranking["notes"] == ["no comparisons yet: no ranking"]


def test_all_ties_give_no_ranking():
    ranking = rank({("a", "b"): (0, 0, 9), ("a", "c"): (0, 0, 7), ("b", "c"): (0, 0, 8)})
    assert [row["log_strength"] for row in ranking["systems"]] == [None, None, None]
    assert any("all ties" in note for note in ranking["notes"])


def _davidson_log_likelihood(theta: dict, nu: float, votes) -> float:
    """Written out from Davidson (1970), independently of evalsite.stats."""
    total = 0.0
    for (a, b), (wa, wb, t) in votes.items():
        pa, pb = np.exp(theta[a]), np.exp(theta[b])
        d = pa + pb + nu * np.sqrt(pa * pb)
        total += wa * np.log(pa / d) + wb * np.log(pb / d) + t * np.log(nu * np.sqrt(pa * pb) / d)
    return total


NEVER_CHOSEN = {
    ("a", "b"): (30, 20, 10),
    ("a", "c"): (35, 15, 10),
    ("b", "c"): (28, 22, 10),
    ("a", "d"): (12, 0, 0),
    ("b", "d"): (10, 0, 0),
    ("c", "d"): (9, 0, 0),
}


def test_a_system_never_chosen_is_unbounded_below_with_a_one_sided_bound():
    ranking = rank(NEVER_CHOSEN)
    rows = {row["system"]: row for row in ranking["systems"]}
    assert rows["d"]["log_strength"] is None and rows["d"]["unbounded"] == "below"
    assert rows["d"]["ci"][0] is None and rows["d"]["ci"][1] is not None
    assert [row["system"] for row in ranking["systems"]][-1] == "d"
    assert any("never chosen" in note for note in ranking["notes"])

    # The others: the maximum likelihood of their own comparisons, found here by Nelder-Mead.
    others = {k: v for k, v in NEVER_CHOSEN.items() if "d" not in k}

    def negative(x):
        return -_davidson_log_likelihood({"a": 0.0, "b": x[0], "c": x[1]}, np.exp(x[2]), others)

    x = optimize.minimize(negative, np.zeros(3), method="Nelder-Mead", options={"xatol": 1e-8, "fatol": 1e-10}).x
    theta = np.array([0.0, x[0], x[1]])
    theta -= theta.mean()
    for name, value in zip("abc", theta, strict=True):
        assert rows[name]["log_strength"] == pytest.approx(value, abs=2e-3)
    nu = np.exp(x[2])

    # d's likelihood, the others held there, rises without bound as its strength falls: no MLE.
    fixed = dict(zip("abc", theta, strict=True))
    d_votes = {k: v for k, v in NEVER_CHOSEN.items() if "d" in k}
    grid = np.linspace(-40, 0, 81)
    values = [_davidson_log_likelihood({**fixed, "d": g}, nu, d_votes) for g in grid]
    assert np.all(np.diff(values) < 0)  # higher at every lower strength
    # The bound is where that likelihood is chi2_1(0.90) / 2 below its supremum (0).
    bound = rows["d"]["ci"][1]
    drop = -_davidson_log_likelihood({**fixed, "d": bound}, nu, d_votes)
    assert drop == pytest.approx(stats.chi2.ppf(0.90, 1) / 2, abs=0.02)


def test_an_unconnected_design_is_ranked_within_each_part():
    votes = {
        ("a", "b"): (30, 20, 5),
        ("b", "c"): (25, 25, 5),
        ("a", "c"): (35, 15, 5),
        ("d", "e"): (40, 10, 5),
    }
    ranking = rank(votes)
    rows = {row["system"]: row for row in ranking["systems"]}
    assert {rows[s]["part"] for s in "abc"} == {1} and {rows[s]["part"] for s in "de"} == {2}
    assert sum(rows[s]["log_strength"] for s in "abc") == pytest.approx(0, abs=2e-4)
    assert rows["d"]["log_strength"] == pytest.approx(-rows["e"]["log_strength"], abs=2e-4)
    # Two systems with ties: the closed form. P(d wins) / P(e wins) = pi_d / pi_e.
    assert rows["d"]["log_strength"] - rows["e"]["log_strength"] == pytest.approx(np.log(40 / 10), abs=2e-3)
    assert isinstance(ranking["tie_parameter"], list) and len(ranking["tie_parameter"]) == 2
    assert any("2 parts" in note for note in ranking["notes"])


def test_no_bootstrap_gives_estimates_without_intervals():
    ranking = rank(NEVER_CHOSEN, n_boot=0)
    rows = {row["system"]: row for row in ranking["systems"]}
    assert rows["a"]["log_strength"] is not None and rows["a"]["ci"] == [None, None]


def realism_table(scores_by_system: dict[str, list[int]], raters: list[int]) -> ResponseTable:
    names = list(scores_by_system)
    n_items = len(names) * 2
    items = ItemInfo(
        ids=np.arange(n_items),
        first_system=[name for name in names for _ in range(2)],
        second_system=[""] * n_items,
        emotion=["happy"] * n_items,
        condition=["av"] * n_items,
        sentence=["s1", "s2"] * len(names),
    )
    item, answer, session = [], [], []
    for s, name in enumerate(names):
        for k, score in enumerate(scores_by_system[name]):
            item.append(2 * s + k % 2)
            answer.append(score - 1)
            session.append(raters[k % len(raters)])
    return ResponseTable(
        kind="realism",
        answers=("1", "2", "3", "4", "5"),
        items=items,
        item=np.array(item),
        session=np.array(session),
        answer=np.array(answer),
        swapped=np.zeros(len(item), bool),
    )


def test_one_rater_falls_back_to_the_t_interval_with_a_note():
    scores = {"base": [2, 3, 2, 3, 2, 2], "full": [4, 4, 5, 3, 4, 4]}
    result = kind_of("realism").analyse(realism_table(scores, raters=[7]), rng=np.random.default_rng(0))
    mixed = result["mixed_model"]
    assert "not identified" in mixed["note"] and mixed["variance"] is None
    for name, values in scores.items():
        low, high = stats.t.interval(0.95, len(values) - 1, loc=np.mean(values), scale=stats.sem(values))
        assert mixed["system_effects"][name]["ci"] == pytest.approx([low, high], abs=1e-4)
        assert result["systems"][name]["ci"] == pytest.approx([low, high], abs=1e-4)
    # Two raters: the model is fitted.
    two = kind_of("realism").analyse(realism_table(scores, raters=[1, 2]), rng=np.random.default_rng(0))
    assert "note" not in two["mixed_model"] and two["mixed_model"]["variance"] is not None
