"""Reads for participation: what the participant API sends about a session and its items.

Nothing here names a system: stimuli are referred to by their opaque ``public_id`` only.
"""

from __future__ import annotations

from django.urls import reverse

from evalsite.participation import rows
from evalsite.participation.models import Assignment, Session
from evalsite.studies.models import Item, Study
from evalsite.tasks import kind_of


def session_by_token(token: str) -> Session | None:
    """The session with this token and its study, or None."""
    if "\x00" in token or len(token) > 64:  # never a token; PostgreSQL refuses NUL in text
        return None
    return rows.session_by_token(token)


def study_by_slug(slug: str) -> Study | None:
    """The study with this slug, or None."""
    return rows.study_by_slug(slug)


def progress(session: Session) -> dict:
    """``{"done", "total"}``: rated items answered and in all (the practice item is not counted)."""
    return rows.progress(session)


def item_payload(assignment: Assignment) -> dict:
    """The item as the participant API shows it: slots in screen order, choices, prompt, and for
    the practice item what the participant is told once they have answered it."""
    kind = kind_of(assignment.session.study)
    practice = assignment.item.role == Item.Role.PRACTICE
    extra = {"feedback": kind.practice_feedback(assignment.item)} if practice else {}
    return {
        "id": assignment.item_id,
        "task": kind.name,
        "practice": practice,
        **extra,
        "prompt": kind.prompt,
        "stimuli": [
            {
                "slot": slot,
                "url": reverse("stimulus-media", args=[stimulus.public_id]),
                "media": stimulus.media,
                "duration": round(stimulus.duration, 3),
            }
            for slot, stimulus in kind.slot_stimuli(assignment.item, swapped=assignment.swapped)
        ],
        "choices": [choice.as_json() for choice in kind.choices],
        "allow_replay": assignment.session.study.allow_replay,
    }


def preload_stimuli(session: Session, upcoming: list[Assignment]) -> list[dict]:
    """``{"url", "media"}`` of the upcoming items' stimuli, for the page to preload."""
    kind = kind_of(session.study)
    return [
        {"url": reverse("stimulus-media", args=[stimulus.public_id]), "media": stimulus.media}
        for row in upcoming
        for _, stimulus in kind.slot_stimuli(row.item, swapped=row.swapped)
    ]


def shown_payload(session: Session, current: Assignment | None, upcoming: list[Assignment], progress: dict) -> dict:
    """What ``next`` answers (and ``responses`` carries as ``next``): the item to show now with
    the clips to preload after it, or ``complete`` when there is none."""
    if current is None:
        return {"item": None, "complete": True, "progress": progress}
    return {
        "item": item_payload(current),
        "complete": False,
        "progress": progress,
        "preload": preload_stimuli(session, upcoming),
    }
