"""Issue 22, item 3: no parameter of a staff page can hang a worker or raise a 500; each bad one
is a 400 page naming it. (The speed of the results and of the power calculations is measured by
benchmarks/analysis_speed.py; here each of the reported inputs is answered at all.)"""

from __future__ import annotations

import html

import pytest

from tests.evalsite.factories import bare_stimuli, create_study

pytestmark = pytest.mark.django_db


@pytest.fixture
def studies():
    bare_stimuli(systems=["base", "full"], sentences=["a"], emotions=["happy"])
    common = {"systems": ["base", "full"], "sentences": ["a"], "emotions": ["happy"]}
    return {kind: create_study(kind=kind, **common) for kind in ("preference", "realism")}


@pytest.mark.parametrize(
    ("kind", "query", "named"),
    [
        ("preference", "split=0.6&tie_share=0.2&alpha=0&power=0.8", "alpha=0.0 must be between 0 and 0.5"),
        ("preference", "split=0.6&tie_share=0.2&alpha=0.05&power=1", "power=1.0"),
        ("preference", "split=0.50000001&tie_share=0.2&alpha=0.05&power=0.8", "split"),
        ("preference", "split=nan&tie_share=0.2&alpha=0.05&power=0.8", "split='nan' must be a finite number"),
        ("realism", "difference=0.3&sd=1&alpha=0&power=0.8", "alpha=0.0 must be between 0 and 0.5"),
        ("realism", "difference=0.3&sd=inf&alpha=0.05&power=0.8", "sd='inf' must be a finite number"),
        ("realism", "difference=1e-9&sd=1&alpha=0.05&power=0.8", "difference"),
    ],
)
def test_every_reported_design_input_is_a_400_naming_it(admin_client, studies, kind, query, named):
    answer = admin_client.get(f"/studies/{studies[kind].slug}/design/?{query}")
    assert answer.status_code == 400 and named in html.unescape(answer.content.decode())


@pytest.mark.parametrize(
    ("kind", "query", "code"),
    [
        ("preference", "ci=wald", "invalid_ci"),
        ("realism", "ci=wald", "invalid_ci"),
        ("preference", "ties=maybe", "invalid_option"),
        ("preference", "include_failed_attention=yes", "invalid_filter"),
    ],
)
def test_results_options_out_of_range_are_400s_naming_them(admin_client, studies, kind, query, code):
    slug = studies[kind].slug
    data = admin_client.get(f"/studies/{slug}/results.json?{query}")
    assert data.status_code == 400 and data.json()["error"] == code
    assert query.split("=")[0] in data.json()["message"]
    page = admin_client.get(f"/studies/{slug}/results/?{query}")
    assert page.status_code == 400 and query.split("=")[0] in html.unescape(page.content.decode())
