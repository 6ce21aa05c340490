"""The task kinds, declared: each class says what a participant sees and may answer.

Views, services and the pages never branch on a kind's name; they ask the kind. A kind answers:
which stimulus slots an item shows, the choices (with their keyboard shortcuts), whether an
answer is valid, and how an on-screen answer maps to the canonical one that is analysed
(for preference, "left"/"right" become "first"/"second" once the counterbalanced order is known).
"""

from __future__ import annotations

from dataclasses import dataclass

from evalsite.core.errors import BadRequest
from synthesis import EMOTIONS


@dataclass(frozen=True)
class Choice:
    value: str
    label: str
    key: str

    def as_json(self) -> dict:
        return {"value": self.value, "label": self.label, "key": self.key}


class TaskKind:
    """Base class. Subclasses set ``name``, ``slots``, ``choices`` and ``prompt``."""

    name: str = ""
    slots: tuple[str, ...] = ("main",)
    choices: tuple[Choice, ...] = ()
    prompt: str = ""
    # The canonical answers, as analysed; by default the on-screen values themselves.
    canonical_answers: tuple[str, ...] = ()
    # Whether the screen order of an item's stimuli is counterbalanced across raters.
    counterbalanced: bool = False

    def choice_values(self) -> list[str]:
        return [choice.value for choice in self.choices]

    def validate(self, answer) -> str:
        """Return ``answer`` when it is one of the choices; raise ``BadRequest`` naming it otherwise."""
        if not isinstance(answer, str) or answer not in self.choice_values():
            raise BadRequest(
                f"answer {answer!r} is not one of {', '.join(self.choice_values())}", code="invalid_answer"
            )
        return answer

    def canonical(self, answer: str, *, swapped: bool) -> str:
        """The analysed answer for an on-screen ``answer`` (``swapped``: the item's order on screen)."""
        return answer

    def slot_stimuli(self, item, *, swapped: bool) -> list[tuple[str, object]]:
        """(slot, stimulus) pairs in screen order."""
        return [("main", item.first)]

    def all_canonical_answers(self) -> list[str]:
        return list(self.canonical_answers or self.choice_values())


class PreferenceKind(TaskKind):
    name = "preference"
    slots = ("left", "right")
    choices = (
        Choice("left", "Left is better", "1"),
        Choice("none", "No preference", "2"),
        Choice("right", "Right is better", "3"),
    )
    prompt = "Which video looks more natural? Watch both to the end, then choose."
    canonical_answers = ("first", "second", "none")
    counterbalanced = True

    def canonical(self, answer: str, *, swapped: bool) -> str:
        if answer == "none":
            return "none"
        on_left = answer == "left"
        # Not swapped: the item's first stimulus is on the left.
        return "first" if on_left != swapped else "second"

    def slot_stimuli(self, item, *, swapped: bool):
        first, second = (item.second, item.first) if swapped else (item.first, item.second)
        return [("left", first), ("right", second)]


class RealismKind(TaskKind):
    name = "realism"
    choices = (
        Choice("1", "1 — completely unreal", "1"),
        Choice("2", "2", "2"),
        Choice("3", "3", "3"),
        Choice("4", "4", "4"),
        Choice("5", "5 — completely real", "5"),
    )
    prompt = "How real does this talking face look? 1 is completely unreal, 5 is completely real."


class EmotionKind(TaskKind):
    name = "emotion"
    choices = tuple(Choice(name, name.capitalize(), str(i + 1)) for i, name in enumerate(EMOTIONS))
    prompt = "Which emotion is the speaker expressing?"


KINDS: dict[str, TaskKind] = {kind.name: kind for kind in (PreferenceKind(), RealismKind(), EmotionKind())}


def kind_of(study) -> TaskKind:
    """The declared kind of a study (or of a kind name)."""
    return KINDS[study if isinstance(study, str) else study.kind]
