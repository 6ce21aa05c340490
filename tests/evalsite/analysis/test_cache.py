"""Results are computed once per change of a study's data: a repeated request reads them back, a
new answer or a failed attention check makes them stale (served at once, recomputed in the
background), and the options each have their own result."""

from __future__ import annotations

import pytest

from evalsite.analysis import cache as results_cache
from evalsite.analysis.table import Filters
from evalsite.participation.models import Session
from evalsite.studies.models import Item
from tests.evalsite.factories import bare_stimuli, create_study, record_answers

pytestmark = pytest.mark.django_db


@pytest.fixture
def study():
    bare_stimuli(systems=["base", "full"], sentences=["a", "b"], emotions=["happy"])
    study = create_study(kind="realism", systems=["base", "full"], sentences=["a", "b"], emotions=["happy"])
    items = list(Item.objects.filter(study=study, role="test").values_list("id", flat=True))
    record_answers(study, {item: ["3", "4"] for item in items})
    return study


@pytest.fixture
def computations(monkeypatch):
    """How many times the statistics really ran."""
    calls = []
    real = results_cache.results_build

    def counting(*args, **kwargs):
        calls.append(kwargs.get("options"))
        return real(*args, **kwargs)

    monkeypatch.setattr(results_cache, "results_build", counting)
    return calls


def test_a_second_request_reads_the_stored_result(study, computations):
    first = results_cache.cached_results(study, Filters())
    second = results_cache.cached_results(study, Filters())
    assert len(computations) == 1 and second == first and "stale" not in second


def test_a_new_answer_makes_it_stale_and_it_is_recomputed(study, computations):
    before = results_cache.cached_results(study, Filters())
    items = list(Item.objects.filter(study=study, role="test").values_list("id", flat=True))
    record_answers(study, {items[0]: ["5"]}, prefix="late")
    # Served at once, marked stale; the job (run inline by the tests' task backend) recomputes.
    stale = results_cache.cached_results(study, Filters())
    assert stale["stale"]["computed_at_responses"] == before["n_responses"] == 8
    assert len(computations) == 2
    fresh = results_cache.cached_results(study, Filters())
    assert "stale" not in fresh and fresh["n_responses"] == 9 and len(computations) == 2


def test_a_failed_attention_check_changes_the_data(study, computations):
    results_cache.cached_results(study, Filters())
    Session.objects.filter(study=study, participant_id="r0").update(status="failed_attention")
    assert "stale" in results_cache.cached_results(study, Filters())
    assert results_cache.cached_results(study, Filters())["n_responses"] == 4


def test_filters_and_options_have_results_of_their_own(study, computations):
    results_cache.cached_results(study, Filters())
    results_cache.cached_results(study, Filters(include_failed_attention=True))
    results_cache.cached_results(study, Filters(), ci_method="clopper-pearson")
    assert len(computations) == 3


def test_the_page_says_when_it_shows_a_stale_result(study, client, django_user_model, settings):
    settings.TASKS = {"default": {"BACKEND": "django_tasks.backends.dummy.DummyBackend"}}  # a worker not yet done
    client.force_login(django_user_model.objects.create_user("s", password="pw-long-enough-1", is_staff=True))
    client.get(f"/studies/{study.slug}/results/")
    items = list(Item.objects.filter(study=study, role="test").values_list("id", flat=True))
    record_answers(study, {items[0]: ["5"]}, prefix="late")
    page = client.get(f"/studies/{study.slug}/results/").content.decode()
    assert "new responses have come in" in page and "shows the 8 responses" in page


def test_default_options_and_no_options_share_one_result(computations):
    # The stopping check stores without options, the page asks with the defaults spelled out.
    bare_stimuli(systems=["base", "full"], sentences=["a"], emotions=["happy"])
    study = create_study(kind="preference", systems=["base", "full"], sentences=["a"], emotions=["happy"])
    record_answers(study, {study.items.get().pk: ["first", "second"]})
    results_cache.store(study, Filters(), ci_method="wilson", options=None)
    results_cache.cached_results(study, Filters(), options={"ties": "omit"})
    assert len(computations) == 1
    results_cache.cached_results(study, Filters(), options={"ties": "split"})
    assert len(computations) == 2
