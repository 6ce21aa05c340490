"""A study's items generated from systems x sentences x emotions x conditions, as the admin's
"Generate items" page makes them, with what the design will cost before anything is written.

The rated items come from the spec files' own planner (``spec.plan_rated_items``) and are checked
by the same rules (``spec.item_list_problems``), so a study set up in the admin and one from a
spec file get the same items.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from django.db import transaction

from evalsite.studies.jobs import TRAP_SYSTEM
from evalsite.studies.models import Item, Sentence, Study
from evalsite.studies.spec import Catalogue, check_item, item_list_problems, plan_rated_items
from evalsite.tasks import KINDS

# Seconds a participant spends on consent, instructions and the sound check, before any item.
BRIEFING_SECONDS = 90


@dataclass(frozen=True)
class Design:
    """What the admin chose: the factors crossed into items, the checks, and the pay."""

    systems: list[str]
    sentences: list[str]
    emotions: list[str]
    conditions: list[str]
    ratings_per_item: int
    practice_sentence: str = ""
    trapping_cards: bool = False
    seconds_per_answer: float = 5.0
    pay_per_hour: float = 9.0
    platform_fee_percent: float = 0.0


@dataclass(frozen=True)
class Estimate:
    """What a design asks of the crowd, before any item exists.

    Attributes
    ----------
    rated_items, checks : int
        Items analysed; practice and attention-check items every participant also answers.
    ratings : int
        ``rated_items * ratings_per_item``: the complete ratings the study waits for.
    per_participant : int
        Rated items each participant answers (the study's setting, or every item if fewer).
    participants : int
        Complete participants needed: ``ceil(ratings / per_participant)``.
    minutes : float
        Expected minutes per participant: briefing, then every item's clips watched to the end
        and ``seconds_per_answer`` to answer.
    cost : float
        ``participants * minutes / 60 * pay_per_hour``, with the platform's fee on top.
    """

    rated_items: int
    checks: int
    ratings: int
    per_participant: int
    participants: int
    minutes: float
    cost: float


@dataclass
class Generation:
    """The items a design makes (``items``, as ``Item`` fields), or why it cannot (``problems``)."""

    items: list[dict]
    problems: list[str]
    estimate: Estimate
    missing_cards: list[tuple[str, str]] = field(default_factory=list)  # (answer, modality)


def plan_generation(study: Study, design: Design) -> Generation:
    """The items of ``design`` for ``study`` and what they will cost, nothing written."""
    kind = KINDS[study.kind]
    problems: list[str] = []
    catalogue = Catalogue()
    items = plan_rated_items(
        kind,
        design.systems,
        design.sentences,
        design.emotions,
        design.conditions,
        design.ratings_per_item,
        catalogue,
        problems,
    )
    if not items and not problems:
        problems.append("the choices make no items: pick at least two systems for a pair, one otherwise")
    found = [item for item in items if item["first"] is not None]
    if design.practice_sentence:
        if design.practice_sentence in design.sentences:
            problems.append(
                f"the practice sentence {design.practice_sentence!r} is also rated: choose one the study does not rate"
            )
        else:
            items.append(_practice(kind, design, catalogue, problems))
    missing_cards = []
    if design.trapping_cards:
        answer = kind.card_answer()
        for condition in design.conditions:
            card = catalogue.by_key.get((TRAP_SYSTEM, "", "", condition, "trap", answer))
            if card is None:
                missing_cards.append((answer, condition))
                continue
            partner = next((i["first"] for i in found if i["condition"] == condition), None)
            items.append(check_item(card, partner if kind.paired else None, Item.Role.TRAP, kind.trap_expected(answer)))
        if missing_cards:
            problems.append(
                "no trapping card for "
                + ", ".join(f"{answer!r} in {condition}" for answer, condition in missing_cards)
                + ": make the missing cards (the button below) and generate again once they are made"
            )
    if not problems:
        problems += item_list_problems(kind, items)
    return Generation(items, problems, estimate(study, design, items), missing_cards)


def _practice(kind, design: Design, catalogue: Catalogue, problems: list[str]) -> dict:
    """The practice item: the design's first system(s), emotion and condition, on the practice sentence."""
    systems = design.systems[: 2 if kind.paired else 1]
    refs = [
        {
            "system": system,
            "sentence": design.practice_sentence,
            "emotion": design.emotions[0] if design.emotions else "",
            "modality": design.conditions[0] if design.conditions else "av",
        }
        for system in systems
    ]
    stimuli = [catalogue.find(problems, "the practice item", ref) for ref in refs]
    if kind.paired and len(stimuli) < 2:
        problems.append("a paired practice item needs two systems")
        stimuli.append(None)
    return check_item(stimuli[0], stimuli[1] if kind.paired else None, Item.Role.PRACTICE, None)


def estimate(study: Study, design: Design, items: list[dict]) -> Estimate:
    rated = [item for item in items if item["role"] == Item.Role.TEST]
    checks = len(items) - len(rated)
    per_participant = min(study.items_per_participant, len(rated))
    ratings = len(rated) * design.ratings_per_item
    participants = math.ceil(ratings / per_participant) if per_participant else 0

    def seconds(item) -> float:  # every clip is watched to the end, then answered
        clips = [s.duration for s in (item["first"], item["second"]) if s is not None]
        return sum(clips) + design.seconds_per_answer

    mean_rated = sum(map(seconds, rated)) / len(rated) if rated else 0.0
    checks_seconds = sum(seconds(item) for item in items if item["role"] != Item.Role.TEST)
    minutes = (BRIEFING_SECONDS + per_participant * mean_rated + checks_seconds) / 60
    cost = participants * minutes / 60 * design.pay_per_hour * (1 + design.platform_fee_percent / 100)
    return Estimate(len(rated), checks, ratings, per_participant, participants, round(minutes, 1), round(cost, 2))


@transaction.atomic
def items_replace(study: Study, generation: Generation, ratings_per_item: int) -> int:
    """Replace ``study``'s items with ``generation``'s; refused once anyone has taken part (their
    answers belong to the items they saw). Returns the number of items made."""
    study = Study.objects.select_for_update().get(pk=study.pk)
    if generation.problems:
        raise ValueError("; ".join(generation.problems))
    if study.sessions.exists():
        raise ValueError(
            f"study {study.slug!r} has participants already; its items stay as they were answered "
            "(make a new study for other items)"
        )
    sentence_ids = dict(Sentence.objects.values_list("key", "id"))
    study.items.all().delete()
    made = Item.objects.bulk_create(
        Item(study=study, sentence_id=sentence_ids.get(item.get("sentence_key")), **_item_fields(item))
        for item in generation.items
    )
    study.ratings_per_item = ratings_per_item
    study.save(update_fields=["ratings_per_item"])
    return len(made)


def _item_fields(item: dict) -> dict:
    return {k: v for k, v in item.items() if k != "sentence_key"}


__all__ = ["Design", "Estimate", "Generation", "estimate", "items_replace", "plan_generation"]
