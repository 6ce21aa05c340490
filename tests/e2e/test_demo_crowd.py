"""make demo-crowd: simulated participants fill a study through the live site's API."""

from __future__ import annotations

import pytest
from django.core.management import call_command

from evalsite.analysis.results import results_build
from evalsite.participation.models import Session
from evalsite.studies.models import Item
from tests.evalsite.factories import add_stimuli, create_study

pytestmark = pytest.mark.django_db(transaction=True)


@pytest.mark.slow
def test_demo_crowd_fills_a_study_over_http(live_server, clip_library, media_root):
    add_stimuli(clip_library, systems=["full", "original"], sentences=["s1"], emotions=["sad"], seconds=0.2)
    study = create_study(
        slug="crowded",
        kind="realism",
        systems=["full", "original"],
        sentences=["s1"],
        emotions=["sad"],
        ratings_per_item=4,
        items_per_participant=2,
    )
    call_command(
        "demo_crowd", base_url=live_server.url, studies=["crowded"], careless=0.0, threads=1
    )  # the in-memory test database takes one writer at a time
    for item in study.items.filter(role=Item.Role.TEST):
        assert item.assignments.filter(answered__isnull=False).count() == 4
    assert Session.objects.filter(study=study, status=Session.Status.COMPLETED).count() == 4
    result = results_build(study)["realism"]["systems"]
    assert result["original"]["n"] == 4 and result["full"]["n"] == 4
    assert all(1 <= r["mean"] <= 5 for r in result.values())
