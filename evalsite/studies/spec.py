"""The study spec (docs/study-spec.md): parse and validate JSON into a plan of a study and its items.

Validation is complete before anything is written: every problem is collected, and each names
what is wrong and where, e.g. the stimulus a preference pair is missing.
"""

from __future__ import annotations

import itertools
import urllib.parse
from dataclasses import dataclass, field

from evalsite.studies.models import Item, Sentence, Stimulus, Study, System, stopping_problem
from evalsite.tasks import KINDS
from synthesis import EMOTIONS

DEFAULT_CONSENT = (
    "This study is part of research on talking-head synthesis. You will watch or listen to short clips "
    "and answer a question about each. It takes about ten minutes. We record your answers and how long "
    "you take, linked to your platform ID only. You may stop at any time."
)
KNOWN_KEYS = {
    "slug", "title", "kind", "systems", "pairs", "sentences", "emotions", "conditions", "ratings_per_item",
    "items_per_participant", "allow_replay", "reservation_timeout", "platform", "completion_url", "codes",
    "texts", "practice", "gold", "traps", "max_attention_failures", "open", "stopping",
}  # fmt: skip


class SpecError(ValueError):
    """The spec cannot be used; ``problems`` lists every reason."""

    def __init__(self, problems: list[str]):
        super().__init__("; ".join(problems))
        self.problems = problems


@dataclass
class StudyPlan:
    study_fields: dict
    items: list[dict] = field(default_factory=list)


def _stimulus_key(
    system: str, sentence: str, emotion: str, modality: str, role: str = "test", answer: str = ""
) -> tuple:
    return (system, sentence, emotion, modality, role, answer)


class Catalogue:
    """The stimuli in the database, found by (system, sentence, emotion, modality, role)."""

    def __init__(self):
        self.by_key: dict[tuple, Stimulus] = {}
        for stimulus in Stimulus.objects.select_related("system", "sentence"):
            key = _stimulus_key(
                stimulus.system.slug,
                stimulus.sentence.key if stimulus.sentence else "",
                stimulus.emotion,
                stimulus.modality,
                stimulus.role,
                stimulus.trap_answer,
            )
            self.by_key.setdefault(key, stimulus)
            # A trapping card is also found without naming its answer (the first one made).
            self.by_key.setdefault(key[:5] + ("",), stimulus)

    def find(self, problems: list[str], where: str, ref) -> Stimulus | None:
        if not isinstance(ref, dict) or "system" not in ref:
            problems.append(f"{where}: a stimulus is an object with system, sentence, emotion, modality")
            return None
        key = _stimulus_key(
            str(ref["system"]),
            str(ref.get("sentence", "")),
            str(ref.get("emotion", "")),
            str(ref.get("modality", "av")),
            str(ref.get("role", "test")),
            str(ref.get("trap_answer", "")),
        )
        found = self.by_key.get(key)
        if found is None:
            problems.append(
                f"{where}: no stimulus for system {key[0]!r}, sentence {key[1]!r}, emotion {key[2]!r}, "
                f"modality {key[3]!r}"
                + (f", role {key[4]!r}" if key[4] != "test" else "")
                + (f", trap_answer {key[5]!r}" if key[5] else "")
            )
        return found


def _list_of_strings(spec: dict, name: str, problems: list[str], default=None) -> list[str]:
    value = spec.get(name, default)
    if not isinstance(value, list) or not value or not all(isinstance(v, str) for v in value):
        problems.append(f"{name!r} must be a non-empty list of strings")
        return []
    twice = sorted({v for v in value if value.count(v) > 1})
    if twice:
        problems.append(f"{name!r} lists {', '.join(map(repr, twice))} more than once")
    return value


# The largest value each count may take: beyond any real study, far below the database's limits
# (10**20 ratings per item once reached the database and failed there).
LIMITS = {
    "ratings_per_item": 100_000,
    "items_per_participant": 10_000,
    "reservation_timeout": 7 * 24 * 3600,
    "max_attention_failures": 1_000,
}


def _whole_number(spec: dict, name: str, default: int, problems: list[str], least: int = 1) -> int:
    value, most = spec.get(name, default), LIMITS[name]
    if isinstance(value, bool) or not isinstance(value, int) or not least <= value <= most:
        problems.append(f"{name!r} must be a whole number from {least} to {most:,}, not {value!r}")
        return default
    return value


def completion_url_problem(url, platform: str) -> str | None:
    if not isinstance(url, str):
        return f"'completion_url' must be a string, not {url!r}"
    if not url:
        return None
    parts = urllib.parse.urlsplit(url)
    if parts.scheme not in ("http", "https") or not parts.netloc:
        return f"'completion_url' must be an http or https address, not {url!r}"
    if platform == Study.Platform.GENERIC and "{code}" not in url:
        return "'completion_url' must contain {code} where the completion code goes"
    return None


def _length_problems(fields: dict) -> list[str]:
    """Every value longer than its model field allows, named by the field."""
    out = []
    for name, value in fields.items():
        limit = getattr(Study._meta.get_field(name), "max_length", None)
        if limit and isinstance(value, str) and len(value) > limit:
            out.append(f"{name!r} has {len(value)} characters; at most {limit}")
    return out


def plan_study(spec: dict) -> StudyPlan:
    """Validate ``spec`` against the database; return the plan or raise ``SpecError``."""
    if not isinstance(spec, dict):
        raise SpecError(["the spec must be a JSON object"])
    problems: list[str] = [f"unknown key {key!r}" for key in sorted(set(spec) - KNOWN_KEYS)]
    slug, kind_name = spec.get("slug"), spec.get("kind")
    if not isinstance(slug, str) or not slug or not slug.replace("-", "").replace("_", "").isalnum():
        problems.append(f"'slug' must be letters, digits, - and _, not {slug!r}")
    elif Study.objects.filter(slug=slug).exists():
        problems.append(f"a study {slug!r} exists already; choose another slug")
    if kind_name not in KINDS:
        raise SpecError([*problems, f"'kind' must be one of {', '.join(KINDS)}, not {kind_name!r}"])
    systems = _list_of_strings(spec, "systems", problems)
    known_systems = set(System.objects.values_list("slug", flat=True))
    problems += [
        f"unknown system {s!r} (known: {', '.join(sorted(known_systems)) or 'none'})"
        for s in systems
        if s not in known_systems
    ]
    sentences = _list_of_strings(spec, "sentences", problems)
    known_sentences = set(Sentence.objects.values_list("key", flat=True))
    problems += [f"unknown sentence {s!r}" for s in sentences if s not in known_sentences]
    emotions = _list_of_strings(spec, "emotions", problems, default=["neutral"])
    problems += [f"unknown emotion {e!r} (use {', '.join(EMOTIONS)})" for e in emotions if e not in EMOTIONS]
    conditions = _list_of_strings(spec, "conditions", problems, default=["av"])
    problems += [
        f"unknown condition {c!r} (use av, video, audio)" for c in conditions if c not in Stimulus.Modality.values
    ]
    ratings = _whole_number(spec, "ratings_per_item", 10, problems)
    per_participant = _whole_number(spec, "items_per_participant", 20, problems)
    timeout = _whole_number(spec, "reservation_timeout", 1800, problems)
    max_failures = _whole_number(spec, "max_attention_failures", 0, problems, least=0)
    codes = spec.get("codes", {})
    if not isinstance(codes, dict) or not all(
        isinstance(codes.get(k), str) and codes.get(k) for k in ("completed", "failed_attention", "no_consent")
    ):
        problems.append("'codes' must give completed, failed_attention and no_consent as non-empty strings")
        codes = {}
    elif len({codes["completed"], codes["failed_attention"], codes["no_consent"]}) < 3:
        problems.append("the three completion codes must differ")
    elif "expired" in codes and (
        not isinstance(codes["expired"], str)
        or not 0 < len(codes["expired"]) <= 40
        or codes["expired"] in (codes["completed"], codes["failed_attention"])
    ):
        problems.append("'codes.expired' (optional) must be a string of 1-40 characters unlike the other codes")
    texts = spec.get("texts", {}) if isinstance(spec.get("texts", {}), dict) else {}
    platform = spec.get("platform", Study.Platform.PROLIFIC)
    if platform not in Study.Platform.values:
        problems.append(f"'platform' must be one of {', '.join(Study.Platform.values)}, not {platform!r}")
    completion_url = spec.get("completion_url", "")
    problem = completion_url_problem(completion_url, platform)
    if problem:
        problems.append(problem)
        completion_url = ""
    if not isinstance(spec.get("title", ""), str):
        problems.append(f"'title' must be a string, not {spec['title']!r}")

    stopping = spec.get("stopping", {})
    if not isinstance(stopping, dict) or set(stopping) - {"rule", "precision", "adaptive"}:
        problems.append("'stopping' must be an object with rule, precision and adaptive")
        stopping = {}
    problem = stopping_problem(kind_name, stopping.get("rule", "none"), stopping.get("precision"), KINDS)
    if problem:
        problems.append(f"'stopping': {problem[1]}")
    if not isinstance(stopping.get("adaptive", False), bool):
        problems.append("'stopping': 'adaptive' must be true or false")

    catalogue = Catalogue()
    kind = KINDS[kind_name]
    if "pairs" in spec and not kind.paired:
        problems.append(f"'pairs' is for paired kinds; a {kind.name} study rates each system on its own")
    pairs = spec.get("pairs") if kind.paired else None
    items = plan_rated_items(kind, systems, sentences, emotions, conditions, ratings, catalogue, problems, pairs=pairs)
    items += _attention_items(spec, kind, catalogue, problems)
    if not problems:  # (a stimulus not found is named already)
        problems += item_list_problems(kind, items)
    if problems:
        raise SpecError(problems)
    sentence_ids = dict(Sentence.objects.values_list("key", "id"))
    for item in items:
        item["sentence_id"] = sentence_ids.get(item.pop("sentence_key", None))
    study_fields = {
        "slug": slug,
        "title": spec.get("title") or slug,
        "kind": kind.name,
        "is_open": bool(spec.get("open", True)),
        "platform": platform,
        "ratings_per_item": ratings,
        "items_per_participant": per_participant,
        "allow_replay": bool(spec.get("allow_replay", True)),
        "reservation_timeout": timeout,
        "max_attention_failures": max_failures,
        "consent_text": texts.get("consent") or DEFAULT_CONSENT,
        "instructions": texts.get("instructions") or kind.instructions,
        "completion_url": completion_url,
        "code_completed": codes["completed"],
        "code_failed_attention": codes["failed_attention"],
        "code_no_consent": codes["no_consent"],
        "code_expired": codes.get("expired", ""),
        "stopping_rule": stopping.get("rule", "none"),
        "stopping_precision": stopping.get("precision"),
        "adaptive_assignment": bool(stopping.get("adaptive", False)),
    }
    problems = _length_problems(study_fields)
    if problems:
        raise SpecError(problems)
    return StudyPlan(study_fields, items)


def plan_rated_items(
    kind, systems, sentences, emotions, conditions, ratings, catalogue, problems, *, pairs=None
) -> list[dict]:
    """The rated items of ``systems`` x ``sentences`` x ``emotions`` x ``conditions``: one per
    system for a single-stimulus kind, one per pair of systems (every pair, unless ``pairs``
    names them) for a paired kind. A missing stimulus is named in ``problems``.

    One planner for spec files and the admin's item generation, so both make the same items.
    A pair's screen order is counterbalanced as its item is served (half of its raters see it
    swapped: ``Item.complete_swapped``), so the stored order does not matter.
    """
    items: list[dict] = []
    cells = list(itertools.product(sentences, emotions, conditions))
    if not kind.paired:
        for system, (sentence, emotion, condition) in itertools.product(systems, cells):
            ref = {"system": system, "sentence": sentence, "emotion": emotion, "modality": condition}
            items.append(
                _item(catalogue.find(problems, f"item {system}", ref), None, sentence, emotion, condition, ratings)
            )
        return items
    pairs = pairs or [list(p) for p in itertools.combinations(dict.fromkeys(systems), 2)]
    if not isinstance(pairs, list):
        problems.append("'pairs' must be a list of [system, system]")
        return items
    seen: set[frozenset] = set()
    for pair in pairs:
        if not (isinstance(pair, list) and len(pair) == 2 and all(p in systems for p in pair)):
            problems.append(f"pair {pair!r} must be two of the study's systems")
            continue
        if pair[0] == pair[1]:
            problems.append(f"pair {pair!r} compares a system with itself")
            continue
        if frozenset(pair) in seen:
            problems.append(f"pair {pair!r} is given twice (in either order)")
            continue
        seen.add(frozenset(pair))
        for sentence, emotion, condition in cells:
            where = f"pair {pair[0]}/{pair[1]}"
            ref = {"sentence": sentence, "emotion": emotion, "modality": condition}
            first = catalogue.find(problems, where, {**ref, "system": pair[0]})
            second = catalogue.find(problems, where, {**ref, "system": pair[1]})
            items.append(_item(first, second, sentence, emotion, condition, ratings))
    return items


def item_list_problems(kind, items: list[dict]) -> list[str]:
    """What is wrong with a study's planned items: each item by its kind's rules, and a practice
    item that shows a clip the study also rates (the practice would then be a rated item seen
    twice, its rating primed)."""
    problems = []
    for n, item in enumerate(items):
        fields = {k: item[k] for k in ("role", "first", "second", "emotion", "expected")}
        for name, problem in kind.item_problems(**fields).items():
            problems.append(f"item {n + 1} ({item['role']}) {name}: {problem}")
    rated = {s.pk for item in items if item["role"] == Item.Role.TEST for s in (item["first"], item["second"]) if s}
    for item in items:
        if item["role"] == Item.Role.PRACTICE and {s.pk for s in (item["first"], item["second"]) if s} & rated:
            problems.append(practice_overlap_message(item["first"], item["second"]))
    return problems


def practice_overlap_message(first, second) -> str:
    shown = " and ".join(str(s) for s in (first, second) if s)
    return (
        f"the practice item shows {shown}, which the study also rates; practise on a sentence the study does not rate"
    )


def _item(first, second, sentence, emotion, condition, target, role=Item.Role.TEST, expected=None) -> dict:
    return {
        "role": role,
        "first": first,
        "second": second,
        "sentence_key": sentence,
        "emotion": emotion,
        "condition": condition,
        "target_ratings": target,
        "expected": expected or [],
    }


def check_item(first, second, role, expected) -> dict:
    """An unrated item (practice, gold, trap): its emotion and condition are its stimulus's."""
    return _item(
        first, second, None, first.emotion if first else "", first.modality if first else "av", 0, role, expected
    )


def _attention_items(spec: dict, kind, catalogue: Catalogue, problems: list[str]) -> list[dict]:
    """The practice item, gold items (known answers) and trapping items (a card in the clip)."""
    out: list[dict] = []
    paired = kind.paired

    def stimuli(where: str, entry) -> tuple:
        if not isinstance(entry, dict):
            problems.append(f"{where} must be an object")
            return None, None
        ref = entry.get("first", entry if not paired else None)
        first = catalogue.find(problems, where, ref) if ref is not None else None
        if ref is None:
            problems.append(f"{where}: give 'first'" + (" and 'second'" if paired else ""))
        second = catalogue.find(problems, where, entry.get("second")) if paired else None
        return first, second

    if "practice" in spec:
        first, second = stimuli("practice", spec["practice"])
        out.append(check_item(first, second, Item.Role.PRACTICE, None))
    for i, entry in enumerate(spec.get("gold", [])):
        first, second = stimuli(f"gold[{i}]", entry)
        expected = entry.get("expected") if isinstance(entry, dict) else None
        valid = kind.all_canonical_answers()
        if not isinstance(expected, list) or not expected or not all(e in valid for e in expected):
            problems.append(f"gold[{i}]: 'expected' must be a list of answers among {', '.join(valid)}")
        out.append(check_item(first, second, Item.Role.GOLD, expected))
    for i, entry in enumerate(spec.get("traps", [])):
        first, second = stimuli(f"traps[{i}]", entry)
        if first is not None and first.role != Stimulus.Role.TRAP:
            problems.append(f"traps[{i}]: the first stimulus must be a trapping card (role 'trap')")
        expected = kind.trap_expected(first.trap_answer) if first is not None else []
        if expected is None:
            problems.append(
                f"traps[{i}]: the card asks for {first.trap_answer!r}, not an answer of a {kind.name} study"
            )
        out.append(check_item(first, second, Item.Role.TRAP, expected))
    return out


__all__ = ["SpecError", "StudyPlan", "plan_study"]
