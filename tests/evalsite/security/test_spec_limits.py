"""Issue 22, item 8 (specs): a study spec is checked against the model's limits and the kind's
rules before anything is written, every problem named."""

from __future__ import annotations

import pytest
from django.core.management import CommandError, call_command

from evalsite.studies.models import Study
from evalsite.studies.spec import SpecError, plan_study
from tests.evalsite.factories import CODES, bare_stimuli

pytestmark = pytest.mark.django_db


@pytest.fixture(autouse=True)
def stimuli():
    bare_stimuli(systems=["base", "full"], sentences=["a"], emotions=["happy"])


def _spec(**changes) -> dict:
    spec = {"slug": "s", "kind": "preference", "systems": ["base", "full"], "sentences": ["a"], "emotions": ["happy"]}
    return {**spec, "codes": CODES, **changes}


CASES = {
    "a title longer than the field": ({"title": "t" * 201}, "'title' has 201 characters; at most 200"),
    "a code longer than the field": (
        {"codes": {**CODES, "completed": "C" * 41}},
        "'code_completed' has 41 characters; at most 40",
    ),
    "a system twice": ({"systems": ["base", "full", "base"]}, "'systems' lists 'base' more than once"),
    "a sentence twice": ({"sentences": ["a", "a"]}, "'sentences' lists 'a' more than once"),
    "a system paired with itself": ({"pairs": [["base", "base"]]}, "compares a system with itself"),
    "a pair twice": ({"pairs": [["base", "full"], ["full", "base"]]}, "is given twice"),
    "pairs on a realism study": ({"kind": "realism", "pairs": [["base", "full"]]}, "'pairs' is for paired kinds"),
    "a javascript: completion URL": (
        {"completion_url": "javascript:alert(1)//{code}"},
        "must be an http or https address",
    ),
    "a completion URL without a host": ({"completion_url": "https:///{code}"}, "must be an http or https address"),
    "10**20 ratings per item": ({"ratings_per_item": 10**20}, "'ratings_per_item' must be a whole number from 1"),
    "a week and more of reservation": ({"reservation_timeout": 10**9}, "'reservation_timeout' must be a whole number"),
    "a title that is not text": ({"title": ["x"]}, "'title' must be a string"),
}


@pytest.mark.parametrize("name", CASES)
def test_a_bad_spec_is_refused_with_its_problem_named(name):
    changes, expected = CASES[name]
    with pytest.raises(SpecError) as raised:
        plan_study(_spec(**changes))
    assert any(expected in problem for problem in raised.value.problems), raised.value.problems
    assert not Study.objects.exists()


def test_a_good_spec_still_plans_and_the_limits_themselves_pass():
    plan = plan_study(_spec(ratings_per_item=100_000, completion_url="https://example.org/done?c={code}"))
    assert plan.study_fields["ratings_per_item"] == 100_000 and len(plan.items) == 1


def test_a_deeply_nested_spec_file_is_a_one_line_error(tmp_path):
    path = tmp_path / "deep.json"
    path.write_text('{"slug": "x", "practice": ' + "[" * 100_000 + "]" * 100_000 + "}")
    with pytest.raises(CommandError) as raised:
        call_command("create_study", str(path))
    assert raised.value.returncode == 2 and "nests too deeply" in str(raised.value)
    assert "\n" not in str(raised.value)
