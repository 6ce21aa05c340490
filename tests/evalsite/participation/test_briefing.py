"""The instructions' briefing comes from the study: items, checks, practice, time and sound."""

import pytest

from evalsite.participation.briefing import ANSWER_SECONDS, briefing
from evalsite.studies.models import Item
from tests.evalsite.factories import bare_stimuli, create_study

pytestmark = pytest.mark.django_db


def test_a_realism_study_without_practice_or_checks(client):
    bare_stimuli(systems=["full"], sentences=["s1", "s2", "s3"], emotions=["sad"], modalities=["video"])
    study = create_study(
        kind="realism",
        systems=["full"],
        sentences=["s1", "s2", "s3"],
        emotions=["sad"],
        conditions=["video"],
        items_per_participant=2,
    )
    told = briefing(study)
    assert (told.items, told.checks, told.practice, told.sound) == (2, 0, False, False)
    assert told.minutes == 1  # 2 x (2.0 s + 4 s), rounded up to a minute
    page = client.get(f"/s/{study.slug}/").content.decode()
    assert "2 items, about 1 minute in all." in page
    assert "practice" not in page.lower().split("instructions")[1]  # no practice promised
    assert "sound" not in page and "attention" not in page


def test_practice_checks_pairs_and_sound_are_counted(client):
    bare_stimuli(systems=["base", "full"], sentences=[f"s{i}" for i in range(30)], emotions=["happy"])
    study = create_study(
        kind="preference",
        systems=["base", "full"],
        sentences=[f"s{i}" for i in range(30)],
        emotions=["happy"],
        items_per_participant=20,
        practice={
            "first": {"system": "base", "sentence": "s0", "emotion": "happy"},
            "second": {"system": "full", "sentence": "s0", "emotion": "happy"},
        },
    )
    first = study.items.filter(role=Item.Role.TEST).first()
    Item.objects.create(
        study=study,
        role=Item.Role.GOLD,
        first=first.first,
        second=first.second,
        expected={"answer": "left"},
        target_ratings=1,
    )
    told = briefing(study)
    assert (told.items, told.checks, told.practice, told.sound) == (22, 1, True, True)  # 20 + 1 check + practice
    assert told.minutes == -(-22 * (2 * 2.0 + ANSWER_SECONDS) // 60)  # two 2-s clips an item
    page = client.get(f"/s/{study.slug}/").content.decode()
    assert "22 items, about 3 minutes in all." in page
    assert "The first item is a practice item" in page
    assert "1 of the items checks your attention" in page
    assert "headphones" in page
