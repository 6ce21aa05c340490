"""The paper's own numbers: responses built from Table 1 (600 comparisons per test) and from the
recognition rates of section 5.2.3 (1200 per condition) come back as the published percentages."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from evalsite.analysis.results import results_build
from evalsite.studies.models import Item
from tests.evalsite.factories import bare_stimuli, create_study, record_answers
from tests.paper_numbers import RECOGNITION, TABLE_1

pytestmark = pytest.mark.django_db
EMOTIONS = ["neutral", "tender", "angry", "afraid", "happy", "sad"]
SENTENCES = [f"t{i:02d}" for i in range(10)]


def counts_for(percentages, total=600):
    """Whole counts summing to ``total`` whose percentages round to the published ones."""
    for a, b in itertools.product(range(total + 1), repeat=2):
        c = total - a - b
        if c >= 0 and all(round(100 * x / total) == p for x, p in zip((a, b, c), percentages, strict=True)):
            return a, b, c
    raise AssertionError(f"no counts give {percentages}")


@pytest.mark.slow
def test_table_1_is_reproduced():
    systems = ["base", "decomp", "regions", "full", "original"]
    bare_stimuli(systems=systems, sentences=SENTENCES, emotions=EMOTIONS, modalities=["video"])
    study = create_study(
        kind="preference",
        systems=systems,
        pairs=[list(p) for p in TABLE_1],
        sentences=SENTENCES,
        emotions=EMOTIONS,
        conditions=["video"],
        ratings_per_item=10,
    )
    rng = np.random.default_rng(1)
    answers = {}
    items = Item.objects.filter(study=study, role=Item.Role.TEST).select_related("first__system", "second__system")
    by_pair = {}
    for item in items:
        by_pair.setdefault((item.first.system.slug, item.second.system.slug), []).append(item.pk)
    for pair, item_ids in by_pair.items():
        first, second, none = counts_for(TABLE_1[pair])
        pool = np.array(["first"] * first + ["second"] * second + ["none"] * none)
        rng.shuffle(pool)
        for k, item_id in enumerate(sorted(item_ids)):
            answers[item_id] = list(pool[10 * k : 10 * k + 10])
    record_answers(study, answers)
    result = results_build(study)
    assert result["n_responses"] == 4200
    for pair in result["preference"]["pairs"]:
        published = TABLE_1[tuple(pair["systems"])]
        assert pair["n"] == 600
        shown = tuple(round(pair["percent"][k]) for k in ("first", "second", "none"))
        assert shown == published, (pair["systems"], shown, published)
    # full vs original: 14% against 82% of 600 is overwhelming; base vs decomp (36 vs 37) is not.
    by = {tuple(p["systems"]): p for p in result["preference"]["pairs"]}
    assert by[("full", "original")]["p_holm"] < 1e-10
    assert by[("base", "decomp")]["p_holm"] > 0.5
    ranking = [row["system"] for row in result["preference"]["ranking"]["systems"]]
    assert ranking[0] == "original" and ranking[-1] == "base"


def test_section_5_2_3_recognition_rates_are_reproduced():
    # 73% captured footage, 77% synthetic video + audio, 52% video only, 68% audio only; 1200 each.
    groups = RECOGNITION
    bare_stimuli(systems=["original"], sentences=SENTENCES, emotions=EMOTIONS, modalities=["av"])
    bare_stimuli(systems=["regions"], sentences=SENTENCES, emotions=EMOTIONS, modalities=["av", "video", "audio"])
    studies = {}
    for system, conditions in (("original", ["av"]), ("regions", ["av", "video", "audio"])):
        studies[system] = create_study(
            kind="emotion",
            systems=[system],
            sentences=SENTENCES,
            emotions=EMOTIONS,
            conditions=conditions,
            ratings_per_item=20,
        )
    rng = np.random.default_rng(2)
    for system, study in studies.items():
        answers = {}
        for condition in {c for (s, c) in groups if s == system}:
            items = list(Item.objects.filter(study=study, role=Item.Role.TEST, condition=condition).order_by("id"))
            n_correct = round(groups[(system, condition)] * 1200)
            correct = np.zeros(1200, bool)
            correct[rng.choice(1200, n_correct, replace=False)] = True
            for k, item in enumerate(items):
                wrong = [e for e in EMOTIONS if e != item.emotion]
                answers[item.pk] = [item.emotion if correct[20 * k + r] else wrong[rng.integers(5)] for r in range(20)]
        record_answers(study, answers, prefix=f"{system}-")
    for (system, condition), rate in groups.items():
        result = results_build(studies[system])
        group = result["emotion"]["conditions"][condition]
        assert group["recognition"]["n"] == 1200
        assert round(100 * group["recognition"]["rate"]) == round(100 * rate)
        low, high = group["recognition"]["ci"]
        assert low < rate < high and high - low < 0.06  # +-2.5 points at n = 1200
        assert sum(map(sum, group["counts"])) == 1200
