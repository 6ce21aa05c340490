"""Study specs: validation names every problem; a valid spec creates the study and its items."""

from __future__ import annotations

import json

import pytest

from evalsite.studies.models import Item, Study
from evalsite.studies.spec import SpecError, plan_study
from tests.evalsite.factories import CODES, add_stimuli, add_trap
from tests.evalsite.helpers import manage

pytestmark = pytest.mark.django_db


@pytest.fixture
def stimuli(clip_library, media_root):
    return add_stimuli(
        clip_library, systems=["base", "full", "original"], sentences=["s1", "s2", "s0"], emotions=["happy", "sad"]
    )


def spec(**overrides):
    return {
        "slug": "pref",
        "kind": "preference",
        "systems": ["base", "full"],
        "sentences": ["s1", "s2"],
        "emotions": ["happy", "sad"],
        "codes": CODES,
        **overrides,
    }


def test_a_preference_spec_makes_one_item_per_pair_sentence_and_emotion(stimuli):
    plan = plan_study(spec(systems=["base", "full", "original"]))
    rated = [item for item in plan.items if item["role"] == Item.Role.TEST]
    assert len(rated) == 3 * 2 * 2
    pairs = {(item["first"].system.slug, item["second"].system.slug) for item in rated}
    assert pairs == {("base", "full"), ("base", "original"), ("full", "original")}
    for item in rated:
        assert item["first"].sentence_id == item["second"].sentence_id
        assert item["first"].emotion == item["second"].emotion == item["emotion"]


def test_a_missing_stimulus_is_named(stimuli):
    from evalsite.studies.models import Stimulus

    Stimulus.objects.filter(system__slug="full", sentence__key="s2", emotion="sad").delete()
    with pytest.raises(SpecError) as error:
        plan_study(spec())
    assert (
        "pair base/full: no stimulus for system 'full', sentence 's2', emotion 'sad', modality 'av'"
        in error.value.problems
    )


def test_every_problem_is_reported_at_once(stimuli):
    with pytest.raises(SpecError) as error:
        plan_study(
            spec(
                systems=["base", "nosuch"],
                emotions=["joyful"],
                ratings_per_item=0,
                codes={"completed": "A"},
                colour="red",
            )
        )
    text = "; ".join(error.value.problems)
    for fragment in [
        "unknown key 'colour'",
        "unknown system 'nosuch'",
        "unknown emotion 'joyful'",
        "'ratings_per_item' must be a whole number from 1 to 100,000",
        "'codes' must give",
    ]:
        assert fragment in text


def test_unknown_kind_and_taken_slug(stimuli):
    with pytest.raises(SpecError, match="'kind' must be one of preference, realism, emotion"):
        plan_study(spec(kind="ranking"))
    Study.objects.create(
        slug="pref",
        title="t",
        kind="realism",
        consent_text="c",
        instructions="i",
        code_completed="a",
        code_failed_attention="b",
        code_no_consent="c",
    )
    with pytest.raises(SpecError, match="a study 'pref' exists already"):
        plan_study(spec())


def test_trap_items_take_their_expected_answer_from_the_card(stimuli, clip_library):
    add_trap(clip_library, system="cards", answer="angry")
    plan = plan_study(spec(kind="emotion", systems=["full"], traps=[{"first": {"system": "cards", "role": "trap"}}]))
    trap = next(item for item in plan.items if item["role"] == Item.Role.TRAP)
    assert trap["expected"] == ["angry"]
    add_trap(clip_library, system="cards2", answer="7")
    with pytest.raises(SpecError, match="the card asks for '7'"):
        plan_study(
            spec(slug="r", kind="realism", systems=["full"], traps=[{"first": {"system": "cards2", "role": "trap"}}])
        )


@pytest.mark.slow
def test_create_study_command(stimuli, tmp_path, settings):
    path = tmp_path / "spec.json"
    path.write_text(json.dumps(spec(ratings_per_item=10, items_per_participant=4)))
    # The command runs in its own process against a database file of its own.
    env = {
        "DATABASE_URL": f"sqlite:///{tmp_path / 'db.sqlite3'}",
        "DJANGO_MEDIA_ROOT": str(settings.MEDIA_ROOT),
        "DJANGO_SECRET_KEY": "x" * 50,
    }
    assert manage("migrate", env=env).returncode == 0
    result = manage("create_study", str(path), env=env)
    # That database has no stimuli: the command refuses, names them, creates nothing, exits 2.
    assert result.returncode == 2
    assert "no stimulus for system 'base', sentence 's1', emotion 'happy'" in result.stderr
    assert "Traceback" not in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_create_study_command_bad_json(tmp_path):
    path = tmp_path / "spec.json"
    path.write_text("{oops")
    env = {"DATABASE_URL": f"sqlite:///{tmp_path / 'db.sqlite3'}", "DJANGO_SECRET_KEY": "x" * 50}
    result = manage("create_study", str(path), env=env)
    assert result.returncode == 2 and "is not JSON" in result.stderr and "Traceback" not in result.stderr


def test_create_study_command_creates_the_study(stimuli, tmp_path):
    from io import StringIO

    from django.core.management import call_command

    path = tmp_path / "spec.json"
    path.write_text(
        json.dumps(
            spec(
                ratings_per_item=10,
                items_per_participant=4,
                practice={
                    "first": {"system": "original", "sentence": "s0", "emotion": "happy"},
                    "second": {"system": "base", "sentence": "s0", "emotion": "happy"},
                },
            )
        )
    )
    out = StringIO()
    call_command("create_study", str(path), stdout=out)
    study = Study.objects.get(slug="pref")
    assert study.items.filter(role=Item.Role.TEST).count() == 4
    assert study.items.filter(role=Item.Role.PRACTICE).count() == 1
    assert set(study.items.filter(role=Item.Role.TEST).values_list("target_ratings", flat=True)) == {10}
    assert "4 items x 10 ratings" in out.getvalue()


def test_a_practice_item_that_is_also_rated_is_refused(stimuli):
    rated_pair = {
        "first": {"system": "base", "sentence": "s1", "emotion": "happy"},
        "second": {"system": "full", "sentence": "s1", "emotion": "happy"},
    }
    with pytest.raises(SpecError) as refused:
        plan_study(spec(practice=rated_pair))
    assert refused.value.problems == [
        "the practice item shows base/s1/happy/av and full/s1/happy/av, which the study also rates; "
        "practise on a sentence the study does not rate"
    ]
    # One clip in common is enough: the practice would prime that clip's rating.
    half = {**rated_pair, "second": {"system": "original", "sentence": "s1", "emotion": "happy"}}
    with pytest.raises(SpecError, match="the practice item shows base/s1/happy/av and original"):
        plan_study(spec(practice=half))
    unrated = {"first": {"system": "original", "sentence": "s0", "emotion": "sad"},
               "second": {"system": "base", "sentence": "s0", "emotion": "sad"}}  # fmt: skip
    assert len(plan_study(spec(practice=unrated)).items) == 5
