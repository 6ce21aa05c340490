"""What the instructions tell a participant about their study, taken from the study itself: the
number of items, the checks among them, the practice item, the expected time and whether the
clips have sound. Written instructions alone promised a practice item to studies without one
and said nothing of checks, length or sound."""

from __future__ import annotations

import math
from dataclasses import dataclass

from django.db.models import Avg, Count, Q

from evalsite.studies.models import Item, Stimulus, Study

# Seconds a participant takes per item beyond playing its clips: reading the question, choosing,
# the next item loading (about what the demo crowd's timings show for one-click answers).
ANSWER_SECONDS = 4.0


@dataclass(frozen=True)
class Briefing:
    """items: every item a participant is shown (practice and checks included); checks: the
    attention checks among them; practice: whether the first is a practice item; minutes:
    the expected time, rounded up; sound: whether any clip has audio."""

    items: int
    checks: int
    practice: bool
    minutes: int
    sound: bool


def briefing(study: Study) -> Briefing:
    """The briefing for ``study`` from its items and their clips (three queries)."""
    counts = study.items.aggregate(
        tests=Count("id", filter=Q(role=Item.Role.TEST)),
        checks=Count("id", filter=Q(role__in=[Item.Role.GOLD, Item.Role.TRAP])),
        practice=Count("id", filter=Q(role=Item.Role.PRACTICE)),
        paired=Count("id", filter=Q(second__isnull=False)),
    )
    shown_tests = min(counts["tests"], study.items_per_participant)
    practice = counts["practice"] > 0
    items = shown_tests + counts["checks"] + (1 if practice else 0)
    stimuli = Stimulus.objects.filter(Q(pk__in=study.items.values("first")) | Q(pk__in=study.items.values("second")))
    clips = stimuli.aggregate(seconds=Avg("duration"), sound=Count("id", filter=~Q(modality=Stimulus.Modality.VIDEO)))
    clips_per_item = 2 if counts["paired"] else 1
    seconds = items * ((clips["seconds"] or 0.0) * clips_per_item + ANSWER_SECONDS)
    return Briefing(
        items=items,
        checks=counts["checks"],
        practice=practice,
        minutes=max(math.ceil(seconds / 60), 1),
        sound=clips["sound"] > 0,
    )
