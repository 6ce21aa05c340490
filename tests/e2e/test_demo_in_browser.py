"""The demo's studies, built from the default actor's corpus and voices, and a participant who
follows a demo link to its completion code in Chromium."""

from __future__ import annotations

import pytest

from evalsite.demo.build import demo_stimuli, demo_studies
from evalsite.studies.models import Item, Stimulus
from tests.e2e.participant import play_all, start_items, wait_for_new_item, wait_until_answerable

pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]


@pytest.fixture
def demo(small_corpus, small_voice, media_root):
    # The small corpus and one small voice stand in for the four AAM voices (speed); the demo code
    # path is the real one.
    voices = dict.fromkeys(("base", "decomp", "regions", "full"), small_voice)
    made = demo_stimuli(corpus_dir=small_corpus[0], voices=voices, size=96)
    return made, demo_studies(made["sentences"])


@pytest.mark.slow
def test_the_demo_builds_the_three_studies_and_a_participant_finishes_one(demo, page, live_server, screenshot_dir):
    made, studies = demo
    by_slug = {s.slug: s for s in studies}
    assert set(by_slug) == {"aam-preference", "realism", "emotion-recognition"}
    n_sentences = len(made["sentences"])
    assert by_slug["aam-preference"].items.filter(role=Item.Role.TEST).count() == 10 * n_sentences * 6
    assert by_slug["realism"].items.filter(role=Item.Role.TEST).count() == 5 * n_sentences * 6
    assert by_slug["emotion-recognition"].items.filter(role=Item.Role.TEST).count() == 2 * 3 * n_sentences * 6
    assert Stimulus.objects.filter(system__slug="original", modality="audio").count() == n_sentences * 6
    traps = {str(i) for i in by_slug["realism"].items.filter(role=Item.Role.TRAP).values_list("id", flat=True)}

    page.goto(f"{live_server.url}/s/realism/?participant=demo-tester")
    page.click("#consent-yes")
    start_items(page)
    shown = None
    for _ in range(40):
        shown = wait_for_new_item(page, shown, timeout=20000)
        if shown is None:
            break
        play_all(page)
        wait_until_answerable(page, timeout=20000)
        if shown and page.locator("#practice-badge").is_hidden() and not (screenshot_dir / "demo-realism.png").exists():
            page.screenshot(path=str(screenshot_dir / "demo-realism.png"), full_page=True)
        # An attentive participant: the trapping card says "please answer 1"; the rest get a 4.
        page.keyboard.press("1" if shown in traps else "4")
    page.wait_for_selector("#done:not([hidden])")
    assert page.locator("#completion-code").inner_text() == "REAL-DONE"
