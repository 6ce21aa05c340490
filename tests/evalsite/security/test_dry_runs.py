"""Issue 22, item 7: dry runs leave nothing behind when they fail, their copies take no
participants, and no behaviour the design page is given can raise a 500."""

from __future__ import annotations

import html

import pytest
from django.core.exceptions import ValidationError

from evalsite.analysis import design
from evalsite.participation.models import Session
from evalsite.studies.models import Study
from tests.evalsite.factories import bare_stimuli, create_study

pytestmark = pytest.mark.django_db


@pytest.fixture
def study():
    bare_stimuli(systems=["base", "full"], sentences=["a", "b"], emotions=["happy"])
    return create_study(
        kind="preference", systems=["base", "full"], sentences=["a", "b"], emotions=["happy"], ratings_per_item=3
    )


@pytest.fixture
def staff(client, django_user_model):
    client.force_login(django_user_model.objects.create_user("s", password="pw-long-enough-1", is_staff=True))
    return client


def _dry_run(client, study, behaviour, raters="5"):
    return client.post(f"/studies/{study.slug}/design/", {"raters": raters, "behaviour": behaviour})


def test_a_dry_run_that_fails_part_way_leaves_no_copy(study, monkeypatch):
    real = design.simulate_raters

    def fails_after_filling(copy, behaviour, n, **kw):
        real(copy, behaviour, n, **kw)
        raise RuntimeError("the worker died")

    monkeypatch.setattr(design, "simulate_raters", fails_after_filling)
    with pytest.raises(RuntimeError):
        design.dry_run(study, {"ties": 0.5}, 3)
    assert list(Study.objects.values_list("slug", flat=True)) == [study.slug]
    assert Session.objects.count() == 0


def test_a_copy_takes_no_participants_even_when_opened(client, staff, study):
    assert _dry_run(staff, study, '{"ties": 0.2}').status_code == 302
    copy = Study.objects.get(dry_run_of=study)
    assert not copy.is_open and copy.sessions.count() > 0  # filled by simulated raters only
    body = {"participant_id": "real-person", "consent": True, "browser_key": "k" * 20}
    refused = client.post(f"/api/v1/studies/{copy.slug}/sessions", body, content_type="application/json")
    assert refused.status_code == 409 and refused.json()["error"] == "study_closed"
    # Opened by hand (the admin refuses it: below), it still takes no one.
    Study.objects.filter(pk=copy.pk).update(is_open=True)
    refused = client.post(f"/api/v1/studies/{copy.slug}/sessions", body, content_type="application/json")
    assert refused.status_code == 409 and refused.json()["error"] == "study_closed"
    assert not copy.sessions.filter(participant_id="real-person").exists()
    copy.refresh_from_db()
    with pytest.raises(ValidationError, match="cannot be opened"):
        copy.clean()
    # The participant page says it is closed.
    assert "closed" in client.get(f"/s/{copy.slug}/").content.decode().lower()


@pytest.mark.parametrize(
    ("behaviour", "named"),
    [
        ("[" * 1000 + "]" * 1000, "nests deeper"),
        ('{"a":' * 50 + "1" + "}" * 50, "nests deeper"),
        ("[]", "JSON object"),
        ('"ties"', "JSON object"),
        ('{"ties": NaN}', "NaN"),
        ('{"ties": 1e999}', "behaviour"),
        ('{"ties": -1}', "ties"),
        ('{"ties": "half"}', "ties"),
        ('{"ties": true}', "ties"),
        ('{"strengths": 3}', "strengths"),
        ('{"strengths": {"full": "strong"}}', "strengths"),
        ('{"strengths": {"full": [1]}}', "strengths"),
        ('{"careless": 2}', "careless"),
        ('{"speed": 1}', "unknown parameter 'speed'"),
        ('{"ties": 0.5}' + " " * 30_000, "characters"),
        ("{oops", "not JSON"),
    ],
)
def test_every_bad_behaviour_is_a_400_page_naming_it_and_makes_no_copy(staff, study, behaviour, named):
    answer = _dry_run(staff, study, behaviour)
    page = html.unescape(answer.content.decode())
    assert answer.status_code == 400 and "Dry run not started" in page and named in page, page[-600:]
    assert Study.objects.count() == 1


@pytest.mark.parametrize("raters", ["0", "2001", "-3", "many", "1e3", ""])
def test_bad_rater_counts_are_refused(staff, study, raters):
    answer = _dry_run(staff, study, '{"ties": 0.5}', raters=raters)
    assert answer.status_code == 400 and "raters" in answer.content.decode()
    assert Study.objects.count() == 1


def test_each_kinds_own_parameters_are_checked(study):
    from evalsite.tasks import KINDS

    assert KINDS["realism"].behaviour_problems({"means": {"full": 9}}) == [
        "means['full'] must be a number from 1 to 5, not 9"
    ]
    assert KINDS["emotion"].behaviour_problems({"recognition": {"av": 0.9, "audio": 0.4}}) == []
    assert KINDS["emotion"].behaviour_problems({"recognition": 0.9}) == []
    assert KINDS["emotion"].behaviour_problems({"recognition": 1.5})
    for kind in KINDS.values():
        assert kind.behaviour_problems(kind.default_behaviour) == [], kind.name


def test_the_admin_lists_dry_runs_apart(admin_client, study):
    design.dry_run(study, {"ties": 0.5}, 2)
    staff = admin_client
    listed = staff.get("/admin/studies/study/").content.decode()
    assert f"{study.slug}-dry-run-1" not in listed and study.slug in listed
    runs = staff.get("/admin/studies/study/?dry_runs=only").content.decode()
    assert f"{study.slug}-dry-run-1" in runs
