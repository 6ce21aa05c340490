"""One bot per study kind plays a participant through the JSON API, from entry to completion code."""

from __future__ import annotations

import pytest

from evalsite.participation.models import Response, Session
from tests.evalsite.factories import add_stimuli, add_trap, create_study

pytestmark = pytest.mark.django_db


def play(client, study, participant="bot-1", answer_for=None) -> dict:
    """Take part as a careful participant, as the page does: watch everything, answer, complete."""
    answer_for = answer_for or (lambda item: item["choices"][0]["value"])
    created = client.post(
        f"/api/v1/studies/{study.slug}/sessions",
        {"participant_id": participant, "platform": {"PROLIFIC_PID": participant}, "consent": True},
        content_type="application/json",
    )
    assert created.status_code == 201, created.json()
    token = created.json()["session"]
    seen = []
    nxt = client.get(f"/api/v1/sessions/{token}/next").json()
    while True:
        if nxt["item"] is None:
            assert nxt["complete"] is True
            break
        item = nxt["item"]
        seen.append(item)
        played = {s["slot"]: s["duration"] for s in item["stimuli"]}
        answered = client.post(
            f"/api/v1/sessions/{token}/responses",
            {"item": item["id"], "answer": answer_for(item), "response_ms": 900, "played": played},
            content_type="application/json",
        )
        assert answered.status_code == 201, answered.json()
        nxt = answered.json()["next"]  # the next item comes with the answer, as the page uses it
    done = client.post(f"/api/v1/sessions/{token}/complete", content_type="application/json")
    assert done.status_code == 200
    return {"token": token, "items": seen, **done.json(), "items_total": created.json()["items_total"]}


def test_preference_bot(client, clip_library, media_root):
    add_stimuli(clip_library, systems=["base", "full"], sentences=["s1", "s2"], emotions=["happy", "sad"])
    study = create_study(
        kind="preference",
        systems=["base", "full"],
        sentences=["s1", "s2"],
        emotions=["happy", "sad"],
        items_per_participant=3,
    )
    result = play(client, study)
    assert result["completion_code"] == "C-DONE"
    assert result["redirect_url"] == "https://app.prolific.com/submissions/complete?cc=C-DONE"
    assert len(result["items"]) == 3 == result["items_total"]
    for item in result["items"]:
        assert item["task"] == "preference"
        assert [s["slot"] for s in item["stimuli"]] == ["left", "right"]
        assert [c["value"] for c in item["choices"]] == ["left", "none", "right"]
    # "left" was answered each time; the analysed answer depends on the screen order.
    for response in Response.objects.select_related("assignment"):
        assert response.canonical == ("second" if response.assignment.swapped else "first")


def test_realism_bot(client, clip_library, media_root):
    add_stimuli(clip_library, systems=["full", "original"], sentences=["s1"], emotions=["neutral"])
    study = create_study(
        kind="realism",
        systems=["full", "original"],
        sentences=["s1"],
        emotions=["neutral"],
        platform="generic",
        completion_url="https://example.org/done?code={code}",
    )
    result = play(client, study, answer_for=lambda item: "4")
    assert result["completion_code"] == "C-DONE"
    assert result["redirect_url"] == "https://example.org/done?code=C-DONE"
    assert [c["value"] for c in result["items"][0]["choices"]] == ["1", "2", "3", "4", "5"]
    assert sorted(Response.objects.values_list("answer", flat=True)) == ["4", "4"]


def test_emotion_bot_in_three_conditions(client, clip_library, media_root):
    emotions = ["neutral", "tender", "angry", "afraid", "happy", "sad"]
    add_stimuli(
        clip_library, systems=["full"], sentences=["s1"], emotions=emotions, modalities=["av", "video", "audio"]
    )
    study = create_study(
        kind="emotion",
        systems=["full"],
        sentences=["s1"],
        emotions=emotions,
        conditions=["av", "video", "audio"],
        items_per_participant=18,
    )
    result = play(client, study, answer_for=lambda item: "happy")
    media = sorted(item["stimuli"][0]["media"] for item in result["items"])
    assert media.count("audio") == 6 and media.count("video") == 12
    assert result["completion_code"] == "C-DONE"
    assert Response.objects.filter(canonical="happy").count() == 18


def test_failed_attention_check_gets_its_own_code(client, clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=["s1"], emotions=["neutral", "sad"])
    add_trap(clip_library, system="cards", answer="sad")
    study = create_study(
        kind="emotion",
        systems=["full"],
        sentences=["s1"],
        emotions=["neutral", "sad"],
        traps=[{"first": {"system": "cards", "role": "trap"}}],
    )
    careless = play(client, study, participant="careless", answer_for=lambda item: "neutral")
    assert careless["completion_code"] == "C-ATTN"
    careful = play(client, study, participant="careful", answer_for=lambda item: "sad")
    assert careful["completion_code"] == "C-DONE"
    assert Session.objects.get(participant_id="careless").status == Session.Status.FAILED_ATTENTION
    # The careless ratings were taken back: each item counts the careful participant's only.
    from evalsite.studies.models import Item

    assert list(study.items.filter(role=Item.Role.TEST).values_list("complete_ratings", flat=True)) == [1, 1]


def test_declining_consent_gets_the_no_consent_code_and_no_items_and_blocks_nothing(client, clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=["s1"], emotions=["neutral"])
    study = create_study(kind="realism", systems=["full"], sentences=["s1"], emotions=["neutral"])
    answer = client.post(
        f"/api/v1/studies/{study.slug}/sessions",
        {"participant_id": "p", "consent": False},
        content_type="application/json",
    )
    assert answer.status_code == 201
    assert answer.json()["completion_code"] == "C-NOCON"
    assert answer.json()["items_total"] == 0
    again = client.post(
        f"/api/v1/studies/{study.slug}/sessions",
        {"participant_id": "p", "consent": True},
        content_type="application/json",
    )
    # A decline blocks nothing: someone declining with another's id cannot lock them out.
    assert again.status_code == 201 and "completion_code" not in again.json()
    assert again.json()["items_total"] == 1 and again.json()["session"] != answer.json()["session"]
