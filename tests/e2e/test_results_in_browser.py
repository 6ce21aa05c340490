"""Staff read a study's results in Chromium: tables, figures that load, the design page."""

from __future__ import annotations

import numpy as np
import pytest

from evalsite.studies.models import Item
from tests.evalsite.factories import bare_stimuli, create_study, record_answers

pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]
EMOTIONS = ["neutral", "tender", "angry", "afraid", "happy", "sad"]


def sign_in(page, live_server, django_user_model):
    django_user_model.objects.create_user("analyst", password="a-long-test-password", is_staff=True)
    page.goto(f"{live_server.url}/admin/login/")
    page.fill("#id_username", "analyst")
    page.fill("#id_password", "a-long-test-password")
    page.click("input[type=submit]")
    page.wait_for_url(f"{live_server.url}/admin/")


def figures_loaded(page) -> bool:
    return page.evaluate(
        "[...document.querySelectorAll('.figures img')].every(i => i.complete && i.naturalWidth > 100)"
    )


@pytest.mark.slow
def test_emotion_results_page(page, live_server, django_user_model, screenshot_dir):
    # Two systems, as in Fig. 5 (the synthesis beside the footage): the groups are "system/condition",
    # whose confusion figures once answered 404.
    systems = ["regions", "original"]
    bare_stimuli(systems=systems, sentences=["a", "b", "c"], emotions=EMOTIONS, modalities=["av", "video", "audio"])
    study = create_study(
        kind="emotion",
        title="Emotion recognition",
        systems=systems,
        sentences=["a", "b", "c"],
        emotions=EMOTIONS,
        conditions=["av", "video", "audio"],
        ratings_per_item=20,
    )
    rng = np.random.default_rng(0)
    rates = {"av": 0.77, "video": 0.52, "audio": 0.68}
    answers = {
        item.pk: [
            item.emotion if rng.random() < rates[item.condition] else EMOTIONS[rng.integers(6)] for _ in range(20)
        ]
        for item in Item.objects.filter(study=study)
    }
    record_answers(study, answers)
    sign_in(page, live_server, django_user_model)
    page.goto(f"{live_server.url}/studies/{study.slug}/results/")
    assert page.locator("h2", has_text="Emotion recognition: regions/av").count() == 1
    page.wait_for_function("[...document.querySelectorAll('.figures img')].every(i => i.complete)")
    assert page.locator(".figures img").count() == 7  # six confusion matrices and the recognition bars
    assert figures_loaded(page)
    page.set_viewport_size({"width": 1400, "height": 900})
    page.screenshot(path=str(screenshot_dir / "results-emotion.png"), full_page=True)


@pytest.mark.slow
def test_preference_and_realism_results_pages(page, live_server, django_user_model, screenshot_dir):
    systems = ["base", "decomp", "regions", "full"]
    bare_stimuli(systems=systems, sentences=["a", "b"], emotions=["happy", "angry"], modalities=["video"])
    preference = create_study(
        kind="preference",
        title="AAM preference",
        systems=systems,
        sentences=["a", "b"],
        emotions=["happy", "angry"],
        conditions=["video"],
    )
    rng = np.random.default_rng(1)
    strength = {"base": 0.0, "decomp": 0.1, "regions": 0.4, "full": 0.6}
    answers = {}
    for item in Item.objects.filter(study=preference).select_related("first__system", "second__system"):
        a, b = np.exp(strength[item.first.system.slug]), np.exp(strength[item.second.system.slug])
        p = np.array([a, b, 0.5 * np.sqrt(a * b)])
        answers[item.pk] = list(rng.choice(["first", "second", "none"], 10, p=p / p.sum()))
    record_answers(preference, answers)
    bare_stimuli(systems=["original"], sentences=["a", "b"], emotions=["neutral"])
    bare_stimuli(systems=systems, sentences=["a", "b"], emotions=["neutral"])
    realism = create_study(
        kind="realism",
        title="Realism",
        systems=[*systems, "original"],
        sentences=["a", "b"],
        emotions=["neutral"],
        ratings_per_item=15,
    )
    means = {"base": 2.8, "decomp": 3.1, "regions": 3.4, "full": 3.7, "original": 4.4}
    record_answers(realism, {
        item.pk: [str(int(np.clip(round(rng.normal(means[item.first.system.slug], 0.9)), 1, 5))) for _ in range(15)]
        for item in Item.objects.filter(study=realism).select_related("first__system")
    }, prefix="q")  # fmt: skip
    sign_in(page, live_server, django_user_model)
    page.set_viewport_size({"width": 1400, "height": 900})
    for study, name in ((preference, "preference"), (realism, "realism")):
        page.goto(f"{live_server.url}/studies/{study.slug}/results/")
        page.wait_for_function("[...document.querySelectorAll('.figures img')].every(i => i.complete)")
        assert figures_loaded(page)
        page.screenshot(path=str(screenshot_dir / f"results-{name}.png"), full_page=True)
    page.goto(f"{live_server.url}/studies/{preference.slug}/design/?split=0.6&tie_share=0.2&alpha=0.05&power=0.8")
    assert page.locator("th", has_text="decisive_votes").count() == 1
    page.screenshot(path=str(screenshot_dir / "design-preference.png"), full_page=True)
