"""Results pages and exports: staff only, the documented fields, exclusions stated, figures drawn."""

from __future__ import annotations

import csv
import io
import json

import numpy as np
import pytest

from evalsite.analysis.export import pseudonym
from evalsite.analysis.results import results_build
from evalsite.studies.models import Item
from tests.evalsite.factories import bare_stimuli, create_study, record_answers

pytestmark = pytest.mark.django_db
EMOTIONS = ["neutral", "tender", "angry", "afraid", "happy", "sad"]


@pytest.fixture
def staff(client, django_user_model):
    user = django_user_model.objects.create_user("analyst", password="a-long-test-password", is_staff=True)
    client.force_login(user)
    return client


@pytest.fixture
def realism_study():
    bare_stimuli(systems=["full", "original", "base"], sentences=["a", "b", "c"], emotions=["neutral"])
    study = create_study(
        kind="realism",
        systems=["full", "original", "base"],
        sentences=["a", "b", "c"],
        emotions=["neutral"],
        ratings_per_item=12,
    )
    rng = np.random.default_rng(0)
    means = {"full": 3.6, "original": 4.4, "base": 2.9}
    answers = {}
    for item in Item.objects.filter(study=study).select_related("first__system"):
        answers[item.pk] = [
            str(int(np.clip(round(rng.normal(means[item.first.system.slug], 0.8)), 1, 5))) for _ in range(12)
        ]
    record_answers(study, answers)
    return study


@pytest.fixture
def emotion_study():
    bare_stimuli(systems=["regions"], sentences=["a", "b"], emotions=EMOTIONS, modalities=["av", "audio"])
    study = create_study(
        kind="emotion",
        systems=["regions"],
        sentences=["a", "b"],
        emotions=EMOTIONS,
        conditions=["av", "audio"],
        ratings_per_item=8,
    )
    rng = np.random.default_rng(1)
    answers = {}
    for item in Item.objects.filter(study=study):
        answers[item.pk] = [item.emotion if rng.random() < 0.7 else EMOTIONS[rng.integers(6)] for _ in range(8)]
    record_answers(study, answers)
    return study


def test_results_need_staff(client, realism_study):
    assert client.get(f"/studies/{realism_study.slug}/results/").status_code == 302
    answer = client.get(f"/studies/{realism_study.slug}/results.json")
    assert answer.status_code == 403 and answer.json()["error"] == "staff_only"


def test_realism_json_has_the_documented_fields_and_matches_a_direct_computation(staff, realism_study):
    data = staff.get(f"/studies/{realism_study.slug}/results.json").json()
    assert data["filters"]["failed_attention"] == "excluded"
    systems = data["realism"]["systems"]
    assert set(systems) == {"full", "original", "base"}
    for row in systems.values():
        assert set(row) == {"mean", "ci", "n", "sd", "sequential"} and row["n"] == 36
        low, high = row["sequential"]["mean"]
        assert low <= row["mean"] <= high and high - low > row["ci"][1] - row["ci"][0]  # wider: valid at any time
    assert systems["original"]["mean"] > systems["full"]["mean"] > systems["base"]["mean"]
    mixed = data["realism"]["mixed_model"]
    effects = mixed["system_effects"]
    assert set(effects) == {"full", "original", "base"}
    # With every rater rating every item once, the fixed effects equal the system means.
    for name in effects:
        assert effects[name]["estimate"] == pytest.approx(systems[name]["mean"], abs=0.02)
        low, high = effects[name]["ci"]
        assert low < effects[name]["estimate"] < high
    assert {tuple(c["systems"]) for c in mixed["pairwise"]} == {
        ("base", "full"),
        ("base", "original"),
        ("full", "original"),
    }


def test_emotion_json_and_kappa(staff, emotion_study):
    data = staff.get(f"/studies/{emotion_study.slug}/results.json?ci=clopper-pearson").json()
    av = data["emotion"]["conditions"]["av"]
    assert av["labels"] == EMOTIONS and av["n"] == 96 and av["ci_method"] == "clopper-pearson"
    counts = np.array(av["counts"])
    assert counts.sum() == 96 and (counts.sum(axis=1) == 16).all()
    assert av["recognition"]["rate"] == pytest.approx(np.trace(counts) / 96, abs=1e-4)
    assert set(av["per_emotion"]) == set(EMOTIONS) and av["chance"] == pytest.approx(1 / 6, abs=1e-4)
    assert 0.4 < av["kappa"]["against_truth"] < 0.9 and av["kappa"]["between_raters"] is not None
    for i in range(6):
        for j in range(6):
            assert av["ci_low"][i][j] <= av["rates"][i][j] <= av["ci_high"][i][j]
    assert staff.get(f"/studies/{emotion_study.slug}/results.json?ci=bayes").status_code == 400


def test_failed_attention_participants_are_excluded_unless_asked(staff, clip_library):
    bare_stimuli(systems=["full"], sentences=["a"], emotions=["neutral"])
    study = create_study(kind="realism", systems=["full"], sentences=["a"], emotions=["neutral"])
    item = study.items.get()
    record_answers(study, {item.pk: ["5", "5"]}, prefix="good")
    record_answers(study, {item.pk: ["1"]}, prefix="bad", status="failed_attention")
    default = results_build(study)
    assert default["realism"]["systems"]["full"]["mean"] == 5 and default["filters"]["failed_attention"] == "excluded"
    data = staff.get(f"/studies/{study.slug}/results.json?include_failed_attention=1").json()
    assert data["realism"]["systems"]["full"]["n"] == 3 and data["filters"]["failed_attention"] == "included"


def test_csv_exports_read_as_they_are_and_point_at_what_made_them(staff, emotion_study):
    """pandas reads both CSVs with no options; the filters are in the JSON twin their Link names."""
    import pandas

    answer = staff.get(f"/studies/{emotion_study.slug}/results.csv?include_failed_attention=1")
    text = answer.content.decode()
    assert text.splitlines()[0] == "condition,true,answer,count,row_rate,ci_low,ci_high"
    frame = pandas.read_csv(io.StringIO(text))
    assert len(frame) == 2 * 36 and set(frame["condition"]) == {"av", "audio"}
    link = answer["Link"]
    assert link.startswith(f"</studies/{emotion_study.slug}/results.json?include_failed_attention=1>")
    assert 'rel="describedby"' in link
    described = staff.get(link[1 : link.index(">")]).json()
    assert described["filters"]["failed_attention"] == "included"
    rows = list(csv.DictReader(io.StringIO(text)))
    assert len(rows) == 2 * 36 and {r["condition"] for r in rows} == {"av", "audio"}
    streamed = staff.get(f"/studies/{emotion_study.slug}/responses.csv")
    assert streamed["Link"].startswith(f"</studies/{emotion_study.slug}/responses.json>")
    raw = b"".join(streamed.streaming_content).decode()
    assert len(pandas.read_csv(io.StringIO(raw))) == 192
    records = list(csv.DictReader(io.StringIO(raw)))
    assert len(records) == 192
    assert records[0]["participant"].startswith("P-") and records[0]["participant"] == pseudonym("r0")
    assert all(not r["participant"].startswith("r") for r in records)  # the platform IDs never leave
    assert {"main_system", "answer", "canonical", "response_ms", "played", "session_status"} <= set(records[0])


def test_preference_raw_export_has_screen_positions(staff):
    bare_stimuli(systems=["base", "full"], sentences=["a"], emotions=["happy"])
    study = create_study(kind="preference", systems=["base", "full"], sentences=["a"], emotions=["happy"])
    item = study.items.get()
    record_answers(study, {item.pk: ["first", "first", "second", "none"]})
    data = json.loads(b"".join(staff.get(f"/studies/{study.slug}/responses.json").streaming_content))
    rows = data["responses"]
    assert data["filters"]["failed_attention"] == "excluded"
    # Rater 1 saw the pair swapped: full on the left, and "first" (base) was the right-hand video.
    assert (rows[1]["left_system"], rows[1]["right_system"], rows[1]["answer"]) == ("full", "base", "right")
    assert (rows[0]["left_system"], rows[0]["answer"]) == ("base", "left")
    result = staff.get(f"/studies/{study.slug}/results.json").json()["preference"]["pairs"][0]
    assert result["counts"] == {"first": 2, "second": 1, "none": 1} and result["percent"]["first"] == 50.0
    assert result["by_emotion"]["happy"]["counts"]["first"] == 2


def test_the_ties_option_changes_the_test_and_is_stated(staff):
    bare_stimuli(systems=["base", "full"], sentences=["a"], emotions=["happy"])
    study = create_study(kind="preference", systems=["base", "full"], sentences=["a"], emotions=["happy"])
    item = study.items.get()
    record_answers(study, {item.pk: ["first"] * 14 + ["second"] * 6 + ["none"] * 11})
    from scipy.stats import binomtest, norm

    for ties, expected in [
        ("omit", binomtest(14, 20).pvalue),
        ("split", binomtest(19, 30).pvalue),  # 11 ties: 5 each, one left out
        ("half", 2 * norm.sf(abs((14 + 5.5) / 31 - 0.5) / (0.5 / 31**0.5))),
    ]:
        data = staff.get(f"/studies/{study.slug}/results.json?ties={ties}").json()
        assert data["options"]["ties"] == ties and data["preference"]["ties"]["mode"] == ties
        assert data["preference"]["pairs"][0]["p_value"] == pytest.approx(expected, rel=1e-3)
    page = staff.get(f"/studies/{study.slug}/results/?ties=half").content.decode()
    assert "Ties: half" in page and "?ties=omit" in page
    bad = staff.get(f"/studies/{study.slug}/results.json?ties=some")
    assert bad.status_code == 400 and bad.json()["error"] == "invalid_option" and "'some'" in bad.json()["message"]


@pytest.mark.slow
def test_figures_are_png_and_svg(staff, emotion_study, realism_study):
    for study, names in (
        (emotion_study, ["confusion-av", "confusion-audio", "recognition"]),
        (realism_study, ["realism"]),
    ):
        for name in names:
            png = staff.get(f"/studies/{study.slug}/figures/{name}.png")
            assert png.status_code == 200 and png.content[:8] == b"\x89PNG\r\n\x1a\n"
            svg = staff.get(f"/studies/{study.slug}/figures/{name}.svg")
            assert svg.status_code == 200 and b"<svg" in svg.content[:500]
    assert staff.get(f"/studies/{realism_study.slug}/figures/nothing.png").status_code == 404


def test_results_page_shows_tables_and_figures(staff, emotion_study):
    page = staff.get(f"/studies/{emotion_study.slug}/results/").content.decode()
    assert "Emotion recognition: av" in page and "Fleiss" in page and "figures/recognition.png" in page


def test_export_results_command(tmp_path, emotion_study):
    from django.core.management import call_command

    out = tmp_path / "results.json"
    call_command("export_results", emotion_study.slug, "--format", "json", "-o", str(out))
    data = json.loads(out.read_text())
    assert data["study"]["slug"] == emotion_study.slug and data["emotion"]["conditions"]["audio"]["n"] == 96
    call_command("export_results", emotion_study.slug, "--format", "csv", "--responses", "-o", str(tmp_path / "r.csv"))
    assert (tmp_path / "r.csv").read_text().count("\n") == 1 + 192  # the header and the rows, nothing else
    side = json.loads((tmp_path / "r.csv.meta.json").read_text())  # what made it, beside it
    assert side == {"study": emotion_study.slug, "filters": json.loads(json.dumps(side["filters"]))}
    assert side["filters"]["failed_attention"] == "excluded"
    call_command("export_results", emotion_study.slug, "--format", "csv", "-o", str(tmp_path / "results.csv"))
    assert set(json.loads((tmp_path / "results.csv.meta.json").read_text())) == {"study", "filters", "options"}
    assert not list(tmp_path.glob(".*"))  # no staging files left behind


@pytest.mark.slow
def test_export_results_bad_input(tmp_path):
    from tests.evalsite.helpers import manage

    env = {"DATABASE_URL": f"sqlite:///{tmp_path / 'db.sqlite3'}", "DJANGO_SECRET_KEY": "k" * 50}
    assert manage("migrate", env=env).returncode == 0
    result = manage("export_results", "nope", "-o", str(tmp_path / "x.json"), env=env)
    assert result.returncode == 2 and "no study 'nope'" in result.stderr and "Traceback" not in result.stderr
    assert not (tmp_path / "x.json").exists()
