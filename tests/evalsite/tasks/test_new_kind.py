"""A fourth task kind, defined in one file (lipsync_kind.py) and named in the setting, runs a study
end to end: spec, participant page and API, results page, exports, figure, power, dry run, admin."""

from __future__ import annotations

import time

import pytest

from evalsite.studies.models import Study
from evalsite.tasks import KINDS, kind_of
from tests.evalsite.factories import add_stimuli, create_study

pytestmark = pytest.mark.django_db

BUILT_IN = ["evalsite.tasks.preference", "evalsite.tasks.realism", "evalsite.tasks.emotion"]


@pytest.fixture
def lipsync(settings, clip_library, media_root):
    settings.EVALSITE_TASK_KINDS = [*BUILT_IN, "tests.evalsite.tasks.lipsync_kind"]
    add_stimuli(clip_library, systems=["base", "full"], sentences=["s1", "s2"], emotions=["happy"], seconds=0.2)
    yield create_study(
        kind="lipsync", systems=["base", "full"], sentences=["s1", "s2"], emotions=["happy"], ratings_per_item=3
    )
    settings.EVALSITE_TASK_KINDS = BUILT_IN


def post(client, url, body):
    return client.post(url, body, content_type="application/json")


def play_through(client, study, participant, answer_for):
    """A participant who answers every item through the API, as the page does."""
    started = post(client, f"/api/v1/studies/{study.slug}/sessions", {"participant_id": participant, "consent": True})
    assert started.status_code == 201, started.content
    token = started.json()["session"]
    shown = client.get(f"/api/v1/sessions/{token}/next").json()
    while shown["item"] is not None:
        item = shown["item"]
        assert item["task"] == "lipsync" and [c["value"] for c in item["choices"]] == ["sync", "off"]
        time.sleep(max(s["duration"] for s in item["stimuli"]) + 0.02)
        body = {
            "item": item["id"],
            "answer": answer_for(item),
            "response_ms": 400,
            "played": {s["slot"]: s["duration"] for s in item["stimuli"]},
        }
        answered = post(client, f"/api/v1/sessions/{token}/responses", body)
        assert answered.status_code == 201, answered.content
        shown = answered.json()["next"]
    done = post(client, f"/api/v1/sessions/{token}/complete", {})
    assert done.status_code == 200 and done.json()["completion_code"] == study.code_completed, done.content


def test_a_kind_in_one_file_runs_a_study_end_to_end(client, admin_client, lipsync):
    study = lipsync
    assert study.kind == "lipsync" and study.items.filter(role="test").count() == 4
    # The spec took the kind's own instructions, and the model its label.
    assert study.instructions == kind_of("lipsync").instructions
    assert study.get_kind_display() == "lip-sync judgement"

    document = client.get("/api/v1/openapi.json").json()
    item_schema = document["paths"]["/api/v1/sessions/{token}/next"]["get"]["responses"]["200"]
    assert "lipsync" in str(item_schema)

    page = client.get(f"/s/{study.slug}/").content.decode()
    assert "task-lipsync" in page

    # An answer outside the kind's choices is refused by the kind's own validation.
    started = post(client, f"/api/v1/studies/{study.slug}/sessions", {"participant_id": "x", "consent": True})
    token = started.json()["session"]
    item = client.get(f"/api/v1/sessions/{token}/next").json()["item"]
    time.sleep(0.22)
    refused = post(
        client,
        f"/api/v1/sessions/{token}/responses",
        {"item": item["id"], "answer": "left", "response_ms": 400, "played": {"main": 0.2}},
    )
    assert refused.status_code == 409 and refused.json()["error"] == "invalid_answer"  # a preference answer

    # base is judged out of sync, full in sync, by two raters each.
    def answer_for(item):
        return "sync" if item["id"] in full_items else "off"

    full_items = set(study.items.filter(first__system__slug="full").values_list("id", flat=True))
    play_through(client, study, "p1", answer_for)
    play_through(client, study, "p2", answer_for)

    result = admin_client.get(f"/studies/{study.slug}/results.json").json()
    assert result["lipsync"]["systems"]["full"]["rate"] == 1.0
    assert result["lipsync"]["systems"]["base"]["rate"] == 0.0
    assert result["lipsync"]["systems"]["full"]["n"] == 4
    csv = admin_client.get(f"/studies/{study.slug}/results.csv").content.decode()
    assert "system,rate,n" in csv and "full,1.0,4" in csv

    html = admin_client.get(f"/studies/{study.slug}/results/").content.decode()
    assert '<table class="lipsync">' in html and "best in sync: full" in html
    assert "(lip-sync judgement)" in html
    assert 'src="../figures/lipsync.png' in html
    figure = admin_client.get(f"/studies/{study.slug}/figures/lipsync.png")
    assert figure.status_code == 200 and figure.content[:8] == b"\x89PNG\r\n\x1a\n"

    design = admin_client.get(f"/studies/{study.slug}/design/?rate=0.8&half_width=0.1&alpha=0.05")
    text = design.content.decode()
    assert 'name="half_width"' in text and "<th>ratings</th><td>60</td>" in text

    # The dry run's simulated raters answer through the kind's simulated_answer.
    behaviour = '{"in_sync": {"full": 1.0, "base": 0.0}}'
    ran = admin_client.post(f"/studies/{study.slug}/design/", {"raters": "3", "behaviour": behaviour})
    assert ran.status_code == 302
    copy = Study.objects.get(slug__startswith=f"{study.slug}-dry-run-")
    dry = admin_client.get(f"/studies/{copy.slug}/results.json").json()
    assert dry["lipsync"]["systems"]["full"]["rate"] == 1.0 and dry["lipsync"]["systems"]["base"]["rate"] == 0.0

    # The admin offers the kind among the study kinds.
    form = admin_client.get("/admin/studies/study/add/").content.decode()
    assert '<option value="lipsync">lip-sync judgement</option>' in form


def test_the_setting_decides_which_kinds_there_are(settings):
    settings.EVALSITE_TASK_KINDS = ["evalsite.tasks.realism"]
    assert list(KINDS) == ["realism"]
    settings.EVALSITE_TASK_KINDS = BUILT_IN
    assert list(KINDS) == ["preference", "realism", "emotion"]
