"""Issue 22, item 6: a session whose places all went to others is not sent off as completed."""

from __future__ import annotations

import datetime as dt

import pytest

from evalsite.participation import services
from evalsite.participation.models import Session
from evalsite.studies.models import Study
from tests.evalsite.factories import add_stimuli, create_study

pytestmark = pytest.mark.django_db
T0 = dt.datetime(2026, 12, 1, 9, 0, tzinfo=dt.UTC)


def _answer_all(session, now):
    clock = now
    while (current := services.current_assignment(session, now=clock)) is not None:
        clock += dt.timedelta(seconds=30)
        services.response_record(
            session=session, item=current.item.pk, answer="3", response_ms=900, played={"main": 9.0}, now=clock
        )
    return clock


@pytest.mark.parametrize("expired_code", ["", "C-GONE"])
def test_a_session_that_lost_every_place_ends_expired_with_that_code(clip_library, media_root, expired_code):
    add_stimuli(clip_library, systems=["full"], sentences=["s1"], emotions=["neutral"])
    study = create_study(
        kind="realism", systems=["full"], sentences=["s1"], emotions=["neutral"], ratings_per_item=1,
        items_per_participant=1,
    )  # fmt: skip
    Study.objects.filter(pk=study.pk).update(code_expired=expired_code)
    study.refresh_from_db()
    away = services.session_start(study=study, participant_id="away", consent=True, now=T0).session
    later = T0 + dt.timedelta(seconds=study.reservation_timeout + 60)  # the place lapsed ...
    other = services.session_start(study=study, participant_id="other", consent=True, now=later).session
    _answer_all(other, later)  # ... and someone else filled the item
    back = later + dt.timedelta(minutes=5)
    assert services.current_assignment(away, now=back) is None  # nothing left to answer
    completion = services.session_complete(session=away, now=back)
    assert completion.status == Session.Status.EXPIRED
    assert completion.code == (expired_code or study.code_no_consent) != study.code_completed
    assert services.session_complete(session=away, now=back).code == completion.code  # the same again
    assert services.session_complete(session=other, now=back).status == Session.Status.COMPLETED


def test_the_api_tells_the_outcome(client, clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=["s1"], emotions=["neutral"])
    study = create_study(kind="realism", systems=["full"], sentences=["s1"], emotions=["neutral"])
    session = services.session_start(study=study, participant_id="p", consent=True, now=T0).session
    _answer_all(session, T0)
    done = client.post(f"/api/v1/sessions/{session.token}/complete", content_type="application/json")
    assert done.json()["outcome"] == "completed" and done.json()["completion_code"] == study.code_completed
