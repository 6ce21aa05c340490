"""The participant API's rules: 4xx with a JSON error, and nothing recorded, for every bad request."""

from __future__ import annotations

import itertools

import pytest

from evalsite.participation.models import Assignment, PlaybackEvent, Response, Session
from evalsite.participation.resume import resume_code
from tests.evalsite.factories import add_stimuli, create_study

pytestmark = pytest.mark.django_db


@pytest.fixture
def study(clip_library, media_root):
    add_stimuli(clip_library, systems=["base", "full"], sentences=["s1", "s2"], emotions=["happy"], seconds=0.2)
    return create_study(
        kind="preference", systems=["base", "full"], sentences=["s1", "s2"], emotions=["happy"], items_per_participant=2
    )


def post(client, url, body):
    return client.post(url, body, content_type="application/json")


def start(client, study, participant="p1"):
    """A session started by a browser whose key is ``k`` and the participant's number."""
    body = {"participant_id": participant, "consent": True, "browser_key": f"k{participant[1:]}"}
    answer = post(client, f"/api/v1/studies/{study.slug}/sessions", body)
    assert answer.status_code == 201
    return answer.json()["session"]


def current(client, token):
    return client.get(f"/api/v1/sessions/{token}/next").json()["item"]


def watched(item):
    return {s["slot"]: s["duration"] for s in item["stimuli"]}


def assert_error(answer, status, code):
    assert answer.status_code == status, answer.content
    body = answer.json()
    assert body["error"] == code and body["message"]


def test_the_same_item_twice_is_a_conflict(client, study):
    token = start(client, study)
    item = current(client, token)
    body = {"item": item["id"], "answer": "left", "response_ms": 500, "played": watched(item)}
    assert post(client, f"/api/v1/sessions/{token}/responses", body).status_code == 201
    assert_error(post(client, f"/api/v1/sessions/{token}/responses", body), 409, "already_answered")
    assert Response.objects.count() == 1


@pytest.mark.parametrize(
    ("body", "code"),
    [
        ({"item": "x", "answer": "left", "response_ms": 1, "played": {}}, "invalid_item"),
        ({"answer": "left", "response_ms": 1}, "invalid_item"),
        ({"item": None, "answer": "left", "response_ms": -1}, "invalid_item"),
        ({"item": 1, "answer": "left", "response_ms": "fast"}, "invalid_response_ms"),
        ({"item": 1, "answer": "left", "response_ms": 5, "played": {"left": "all"}}, "invalid_played"),
        ({"item": 1, "answer": "left", "response_ms": 5, "played": []}, "invalid_played"),
    ],
)
def test_malformed_bodies_are_400(client, study, body, code):
    token = start(client, study)
    current(client, token)
    assert_error(post(client, f"/api/v1/sessions/{token}/responses", body), 400, code)
    assert Response.objects.count() == 0


def test_not_json_and_not_an_object_are_400(client, study):
    token = start(client, study)
    url = f"/api/v1/sessions/{token}/responses"
    assert_error(client.post(url, "{not json", content_type="application/json"), 400, "malformed_json")
    assert_error(client.post(url, "[1, 2]", content_type="application/json"), 400, "malformed_json")


def test_an_answer_outside_the_choices_is_400(client, study):
    token = start(client, study)
    item = current(client, token)
    body = {"item": item["id"], "answer": "middle", "response_ms": 500, "played": watched(item)}
    assert_error(post(client, f"/api/v1/sessions/{token}/responses", body), 400, "invalid_answer")
    assert not Assignment.objects.filter(answered__isnull=False).exists()


def test_another_sessions_item_is_400(client, study, clip_library):
    add_stimuli(clip_library, systems=["full"], sentences=["s9"], emotions=["sad"])
    elsewhere = create_study(kind="realism", systems=["full"], sentences=["s9"], emotions=["sad"])
    mine, theirs = start(client, study, "p1"), start(client, elsewhere, "p2")
    their_item = current(client, theirs)
    current(client, mine)
    body = {"item": their_item["id"], "answer": "left", "response_ms": 500, "played": {"main": 1}}
    assert_error(post(client, f"/api/v1/sessions/{mine}/responses", body), 409, "item_not_assigned")
    assert Response.objects.count() == 0


def test_an_item_never_assigned_anywhere_is_400(client, study):
    token = start(client, study)
    current(client, token)
    body = {"item": 999_999, "answer": "left", "response_ms": 500, "played": {}}
    assert_error(post(client, f"/api/v1/sessions/{token}/responses", body), 409, "item_not_assigned")


def test_answering_ahead_of_the_current_item_is_refused(client, study):
    token = start(client, study)
    current(client, token)
    later = Assignment.objects.filter(session__token=token).order_by("position").last()
    body = {"item": later.item_id, "answer": "left", "response_ms": 500, "played": {"left": 5, "right": 5}}
    assert_error(post(client, f"/api/v1/sessions/{token}/responses", body), 409, "out_of_order")
    assert Response.objects.count() == 0


def test_must_watch_every_clip_to_the_end(client, clip_library, media_root):
    add_stimuli(clip_library, systems=["base", "full"], sentences=["s1"], emotions=["happy"], seconds=1.0)
    study = create_study(kind="preference", systems=["base", "full"], sentences=["s1"], emotions=["happy"])
    token = start(client, study)
    item = current(client, token)
    played = watched(item)
    played["right"] = 0.3
    body = {"item": item["id"], "answer": "left", "response_ms": 500, "played": played}
    answer = post(client, f"/api/v1/sessions/{token}/responses", body)
    assert_error(answer, 409, "not_watched")
    assert "right clip" in answer.json()["message"]
    assert Response.objects.count() == 0


def test_an_answer_sooner_than_the_clip_lasts_is_refused(client, clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=["long"], emotions=["sad"], seconds=3.0)
    study = create_study(kind="realism", systems=["full"], sentences=["long"], emotions=["sad"])
    token = start(client, study)
    item = current(client, token)
    # The browser claims it played the whole clip, but the server sent the item moments ago.
    body = {"item": item["id"], "answer": "3", "response_ms": 3100, "played": {"main": 3.0}}
    assert_error(post(client, f"/api/v1/sessions/{token}/responses", body), 409, "answered_too_soon")
    assert Response.objects.count() == 0


def test_complete_before_the_end_is_refused_and_codes_are_not_given(client, study):
    token = start(client, study)
    answer = post(client, f"/api/v1/sessions/{token}/complete", {})
    assert_error(answer, 409, "not_finished")
    assert "C-DONE" not in answer.content.decode()
    assert Session.objects.get(token=token).status == Session.Status.ACTIVE


def test_unknown_session_and_study_are_404(client, study):
    assert_error(client.get("/api/v1/sessions/nope/next"), 404, "unknown_session")
    assert_error(
        post(client, "/api/v1/studies/nope/sessions", {"participant_id": "x", "consent": True}), 404, "unknown_study"
    )


def test_wrong_method_is_405_json(client, study):
    assert_error(client.get(f"/api/v1/studies/{study.slug}/sessions"), 405, "method_not_allowed")


def test_oversize_body_is_413(client, study):
    token = start(client, study)
    body = '{"item": 1, "answer": "' + "x" * 20_000 + '"}'
    assert_error(
        client.post(f"/api/v1/sessions/{token}/responses", body, content_type="application/json"),
        413,
        "payload_too_large",
    )


def test_bad_participant_ids_are_400(client, study):
    for participant in ["", "   ", 7, "x" * 201]:
        answer = post(
            client, f"/api/v1/studies/{study.slug}/sessions", {"participant_id": participant, "consent": True}
        )
        assert_error(answer, 400, "invalid_participant")
    assert Session.objects.count() == 0


def test_an_unfinished_session_resumes_where_it_left_off(client, study):
    token = start(client, study)
    item = current(client, token)
    post(
        client,
        f"/api/v1/sessions/{token}/responses",
        {"item": item["id"], "answer": "none", "response_ms": 1, "played": watched(item)},
    )
    again = post(
        client, f"/api/v1/studies/{study.slug}/sessions", {"participant_id": "p1", "consent": True, "browser_key": "k1"}
    )
    assert again.status_code == 200
    assert again.json() == {"session": token, "items_total": 2, "resumed": True, "resume_code": resume_code(token)}
    following = current(client, token)
    assert following["id"] != item["id"]


def test_a_closed_study_takes_nobody(client, study):
    study.is_open = False
    study.save()
    assert_error(
        post(client, f"/api/v1/studies/{study.slug}/sessions", {"participant_id": "late", "consent": True}),
        409,
        "study_closed",
    )


def test_playback_errors_are_logged(client, study):
    token = start(client, study)
    item = current(client, token)
    answer = post(
        client,
        f"/api/v1/sessions/{token}/events",
        {"item": item["id"], "slot": "left", "event": "error", "detail": "code 4: MEDIA_ERR_SRC_NOT_SUPPORTED"},
    )
    assert answer.status_code == 201
    event = PlaybackEvent.objects.get()
    assert (event.item_id, event.slot, event.event) == (item["id"], "left", "error")
    assert_error(post(client, f"/api/v1/sessions/{token}/events", {"event": "exploded"}), 400, "invalid_event")


def test_responses_never_name_a_system(client, study):
    token = start(client, study)
    texts = [client.get(f"/api/v1/sessions/{token}/next").content.decode()]
    texts.append(client.get(f"/s/{study.slug}/?PROLIFIC_PID=p1").content.decode())
    for text in texts:
        assert "base" not in text.lower() and "full" not in text.lower()


def test_unknown_api_paths_are_json_404(client):
    answer = client.get("/api/v1/studies/no%20such/sessions")
    assert_error(answer, 404, "not_found")
    assert client.get("/no-such-page/").status_code == 404


def test_nul_characters_are_refused_not_failed_on(client, study):
    # PostgreSQL cannot store NUL in text: the API must refuse it before the database fails.
    assert_error(client.get("/api/v1/sessions/ab%00cd/next"), 404, "unknown_session")
    body = {"participant_id": "p\x00q", "consent": True}
    assert_error(post(client, f"/api/v1/studies/{study.slug}/sessions", body), 400, "invalid_participant")
    body = {"participant_id": "p2", "consent": True, "platform": {"STUDY_ID": "a\x00"}}
    assert_error(post(client, f"/api/v1/studies/{study.slug}/sessions", body), 400, "invalid_platform")


def test_next_preloads_the_clips_of_the_item_after_it(client, study):
    token = start(client, study)
    shown = []
    while True:
        body = client.get(f"/api/v1/sessions/{token}/next").json()
        if body["item"] is None:
            break
        shown.append(body)
        item = body["item"]
        answer = {
            "item": item["id"],
            "answer": item["choices"][0]["value"],
            "response_ms": 500,
            "played": watched(item),
        }
        assert post(client, f"/api/v1/sessions/{token}/responses", answer).status_code == 201
    assert len(shown) >= 2
    for this, following in itertools.pairwise(shown):
        assert [p["url"] for p in this["preload"]] == [s["url"] for s in following["item"]["stimuli"]]
    assert shown[-1]["preload"] == []


def test_an_answer_carries_the_next_item_already_served(client, study):
    token = start(client, study)
    first = current(client, token)
    answered = post(
        client,
        f"/api/v1/sessions/{token}/responses",
        {"item": first["id"], "answer": "left", "response_ms": 500, "played": watched(first)},
    )
    assert answered.status_code == 201
    carried = answered.json()["next"]
    assert carried["item"]["id"] != first["id"] and carried["complete"] is False
    assert Assignment.objects.get(session__token=token, item_id=carried["item"]["id"]).served is not None
    assert carried == client.get(f"/api/v1/sessions/{token}/next").json()  # what next answers now
    assert carried["progress"] == answered.json()["progress"] == {"done": 1, "total": 2}
    second = carried["item"]
    last = post(
        client,
        f"/api/v1/sessions/{token}/responses",
        {"item": second["id"], "answer": "right", "response_ms": 500, "played": watched(second)},
    )
    assert last.json()["next"] == {"item": None, "complete": True, "progress": {"done": 2, "total": 2}}
    assert client.get(f"/api/v1/sessions/{token}/next").json() == last.json()["next"]


def test_a_refused_answer_serves_nothing(client, study):
    token = start(client, study)
    item = current(client, token)
    refused = post(
        client, f"/api/v1/sessions/{token}/responses", {"item": item["id"], "answer": "maybe", "response_ms": 5}
    )
    assert_error(refused, 400, "invalid_answer")
    assert "next" not in refused.json()
    assert Assignment.objects.filter(session__token=token, served__isnull=False).count() == 1
