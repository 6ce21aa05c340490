"""Issue 22, item 1: knowing a participant id is not enough to take over or block their session."""

from __future__ import annotations

import pytest

from evalsite.participation.models import Session
from evalsite.participation.resume import resume_code
from evalsite.studies.models import Study
from tests.evalsite.factories import add_stimuli, create_study

pytestmark = pytest.mark.django_db


@pytest.fixture
def study(clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=["s1", "s2"], emotions=["neutral"])
    return create_study(kind="realism", systems=["full"], sentences=["s1", "s2"], emotions=["neutral"])


def _start(client, study, **body):
    body = {"participant_id": "victim", "consent": True, **body}
    return client.post(f"/api/v1/studies/{study.slug}/sessions", body, content_type="application/json")


def _state(study) -> list[tuple]:
    return list(Session.objects.filter(study=study).order_by("pk").values_list("pk", "status", "last_seen"))


def test_another_browser_with_the_participant_id_gets_no_token_and_changes_nothing(client, study):
    started = _start(client, study, browser_key="the-victims-browser")
    assert started.status_code == 201
    before = _state(study)
    for attempt in ({}, {"consent": False}, {"browser_key": "a-guess"}, {"resume_code": "AAAAA-AAAAA"}):
        answer = _start(client, study, **attempt)
        assert answer.status_code == 409 and answer.json()["error"] == "session_elsewhere", attempt
        assert started.json()["session"] not in answer.content.decode()
    assert _state(study) == before  # not even last_seen


def test_the_same_browser_resumes_and_so_does_its_resume_code_from_another_device(client, study):
    started = _start(client, study, browser_key="k").json()
    assert _start(client, study, browser_key="k").json()["session"] == started["session"]  # a reload
    code = started["resume_code"]
    assert code == resume_code(started["session"]) and len(code) == 11
    typed = code.lower().replace("-", " ")  # as a person might type it
    other_device = _start(client, study, browser_key="phone", resume_code=typed)
    assert other_device.status_code == 200 and other_device.json()["session"] == started["session"]


def test_prolific_submission_id_resumes_only_on_a_prolific_study(client, study):
    platform = {"PROLIFIC_PID": "victim", "SESSION_ID": "sub-123"}
    started = _start(client, study, platform=platform, browser_key="k").json()
    assert _start(client, study, platform={**platform, "SESSION_ID": "sub-999"}).status_code == 409
    again = _start(client, study, platform=platform)  # Prolific's own link, another browser
    assert again.status_code == 200 and again.json()["session"] == started["session"]
    Study.objects.filter(pk=study.pk).update(platform=Study.Platform.GENERIC)
    assert _start(client, study, platform=platform).status_code == 409  # not a per-submission id there


def test_declining_with_someones_id_does_not_lock_them_out(client, study):
    declined = _start(client, study, consent=False, browser_key="attacker")
    assert declined.status_code == 201 and declined.json()["items_total"] == 0
    assert _start(client, study, consent=False).status_code == 200  # declined again: the same answer
    arrived = _start(client, study, browser_key="victim")
    assert arrived.status_code == 201 and arrived.json()["items_total"] == 2
    session = Session.objects.get(study=study, participant_id="victim")
    assert session.status == Session.Status.ACTIVE and session.assignments.count() == 2


def test_a_finished_session_is_still_not_started_twice(client, study):
    """Its participant, back with proof, is given their code again (the same session, nothing new);
    anyone else with the id alone gets nothing."""
    started = _start(client, study, browser_key="k").json()
    Session.objects.filter(token=started["session"]).update(status=Session.Status.COMPLETED)
    answer = _start(client, study, browser_key="other")
    assert answer.status_code == 409 and answer.json()["error"] == "already_participated"
    assert "resume code" in answer.json()["message"]
    for proof in ({"browser_key": "k"}, {"browser_key": "other", "resume_code": started["resume_code"].lower()}):
        again = _start(client, study, **proof)
        assert again.status_code == 200, again.json()
        body = again.json()
        assert body["session"] == started["session"] and body["resumed"] is True
        assert (body["completion_code"], body["outcome"]) == (study.code_completed, "completed")
        assert "resume_code" not in body
    assert Session.objects.filter(study=study).count() == 1
    assert Session.objects.get(token=started["session"]).status == Session.Status.COMPLETED


@pytest.mark.parametrize("field", ["browser_key", "resume_code"])
@pytest.mark.parametrize("value", [7, "", "x" * 201, ["k"]])
def test_malformed_proofs_are_400_and_record_nothing(client, study, field, value):
    answer = _start(client, study, **{field: value})
    assert answer.status_code == 400 and answer.json()["error"] == f"invalid_{field}"
    assert not Session.objects.exists()


def test_a_resume_code_or_session_id_with_accents_is_refused_not_a_500(client, study):
    assert _start(client, study, browser_key="the-victims-browser").status_code == 201
    for body in ({"resume_code": "ÉCOLE-ÀÇÑ"}, {"platform": {"SESSION_ID": "sessión"}}):
        refused = _start(client, study, browser_key="another-browser", **body)
        assert refused.status_code == 409 and refused.json()["error"] == "session_elsewhere"
