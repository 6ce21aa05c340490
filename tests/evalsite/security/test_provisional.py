"""Issue 22, item 2: places are held only by sessions that loaded their first item, and a study
holds a bounded number of sessions that did not, so a burst of scripted starts from many
addresses cannot take a study over."""

from __future__ import annotations

import datetime as dt

import pytest

from evalsite.core.errors import Conflict
from evalsite.participation import services
from evalsite.participation.models import Session
from evalsite.participation.ratelimit import TooManyRequests
from tests.evalsite.factories import add_stimuli, create_study

pytestmark = pytest.mark.django_db
T0 = dt.datetime(2026, 12, 1, 9, 0, tzinfo=dt.UTC)


@pytest.fixture
def small_study(clip_library, media_root):
    """Two items, two ratings each, one item per participant: four places."""
    add_stimuli(clip_library, systems=["full"], sentences=["s1", "s2"], emotions=["neutral"])
    return create_study(
        kind="realism", systems=["full"], sentences=["s1", "s2"], emotions=["neutral"], ratings_per_item=2,
        items_per_participant=1, reservation_timeout=1800,
    )  # fmt: skip


def start(study, pid, now):
    return services.session_start(study=study, participant_id=pid, consent=True, now=now).session


def test_scripted_starts_that_never_load_an_item_hold_places_only_briefly(small_study, settings):
    settings.EVALSITE_PROVISIONAL_RESERVATION = 60
    for k in range(4):
        start(small_study, f"bot-{k}", T0)
    with pytest.raises(Conflict, match="all the ratings"):  # held, for now
        start(small_study, "early", T0 + dt.timedelta(seconds=30))
    # A minute later the bots' places have lapsed (they never asked for an item) ...
    real = start(small_study, "real", T0 + dt.timedelta(seconds=61))
    assert services.current_assignment(real, now=T0 + dt.timedelta(seconds=62)) is not None
    # ... and the bots were not charged a completed place: the real participant got one.
    assert real.assignments.count() == 1


def test_a_session_that_loaded_its_item_holds_it_for_the_whole_time_out(small_study, settings):
    settings.EVALSITE_PROVISIONAL_RESERVATION = 60
    sessions = [start(small_study, f"p{k}", T0) for k in range(4)]
    for session in sessions:
        assert services.current_assignment(session, now=T0 + dt.timedelta(seconds=2)) is not None
    later = T0 + dt.timedelta(minutes=20)  # past the provisional time, within the 30-minute time-out
    with pytest.raises(Conflict, match="all the ratings"):
        start(small_study, "late", later)
    assert all(Session.objects.get(pk=s.pk).first_served == T0 + dt.timedelta(seconds=2) for s in sessions)


def test_a_slow_first_load_keeps_its_item_where_there_is_room(small_study, settings):
    settings.EVALSITE_PROVISIONAL_RESERVATION = 60
    slow = start(small_study, "slow", T0)
    item = slow.assignments.get().item_id
    # Back after the provisional time, with nobody else in the study: its item is still there.
    current = services.current_assignment(slow, now=T0 + dt.timedelta(minutes=5))
    assert current is not None and current.item_id == item and not current.withdrawn


def test_a_study_holds_a_bounded_number_of_provisional_sessions(small_study, settings):
    settings.EVALSITE_PROVISIONAL_RESERVATION = 60
    settings.EVALSITE_PROVISIONAL_SESSIONS_PER_STUDY = 2
    first, _ = start(small_study, "a", T0), start(small_study, "b", T0)
    with pytest.raises(TooManyRequests) as refused:
        start(small_study, "c", T0 + dt.timedelta(seconds=1))
    assert refused.value.headers["Retry-After"] == "15"
    assert not Session.objects.filter(participant_id="c").exists()
    services.current_assignment(first, now=T0 + dt.timedelta(seconds=2))  # a loads its item
    assert start(small_study, "c", T0 + dt.timedelta(seconds=3)).assignments.count() == 1
    # Declines hold no places and are not counted.
    services.session_start(study=small_study, participant_id="no", consent=False, now=T0 + dt.timedelta(seconds=4))


def test_the_api_answers_429_with_retry_after(client, small_study, settings):
    settings.EVALSITE_PROVISIONAL_SESSIONS_PER_STUDY = 1
    url = f"/api/v1/studies/{small_study.slug}/sessions"
    body = {"participant_id": "a", "consent": True, "browser_key": "k" * 20}
    assert client.post(url, body, content_type="application/json").status_code == 201
    refused = client.post(url, {**body, "participant_id": "b"}, content_type="application/json")
    assert refused.status_code == 429 and refused.json()["error"] == "rate_limited"
    assert int(refused["Retry-After"]) >= 1


def test_a_resumed_start_after_the_places_lapsed_does_not_take_them_back_from_others(small_study, settings):
    settings.EVALSITE_PROVISIONAL_RESERVATION = 60
    bot = services.session_start(
        study=small_study, participant_id="bot", consent=True, now=T0, browser_key="bots-own-key"
    ).session  # one place, never loaded
    bot_item = bot.assignments.get().item_id
    later = T0 + dt.timedelta(seconds=90)
    others = [start(small_study, f"p{k}", later) for k in range(4)]  # all four places, the bot's too
    for session in others:
        services.current_assignment(session, now=later)
    # The bot starts again with its own browser key (a reload): its item is full now, so it is
    # withdrawn, not counted as a fifth place.
    again = services.session_start(
        study=small_study, participant_id="bot", consent=True, now=later, browser_key="bots-own-key"
    )
    assert again.resumed
    kept = again.session.assignments.filter(withdrawn=False, item_id=bot_item)
    assert not kept.exists()
