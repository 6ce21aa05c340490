"""The instructions' briefing comes from the study: items, checks, practice, time and sound."""

import pytest

from evalsite.participation.briefing import ANSWER_SECONDS, briefing
from evalsite.studies.models import Item
from tests.evalsite.factories import bare_stimuli, create_study

pytestmark = pytest.mark.django_db


def briefing_text(client, study) -> str:
    """The instructions' list of what the study holds, as the participant page shows it."""
    page = client.get(f"/s/{study.slug}/").content.decode()
    return page.split('id="briefing">', 1)[1].split("</ul>", 1)[0]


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
    told_on_page = briefing_text(client, study)
    assert "2 items, about 1 minute in all." in told_on_page
    assert "practice" not in told_on_page  # no practice promised
    assert "sound" not in told_on_page and "attention" not in told_on_page


def test_practice_checks_pairs_and_sound_are_counted(client):
    bare_stimuli(systems=["base", "full"], sentences=[f"s{i}" for i in range(30)], emotions=["happy"])
    study = create_study(
        kind="preference",
        systems=["base", "full"],
        sentences=[f"s{i}" for i in range(1, 30)],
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
    told_on_page = briefing_text(client, study)
    assert "22 items, about 3 minutes in all." in told_on_page
    assert "The first item is a practice item" in told_on_page
    assert "1 of the items checks your attention" in told_on_page
    assert "headphones" in told_on_page
