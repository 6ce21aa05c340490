"""The pages work under the site's Content Security Policy, enforced (no bypass): no violations."""

from __future__ import annotations

import pytest

from tests.e2e.participant import start_items
from tests.evalsite.factories import add_stimuli, create_study

pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]


@pytest.mark.slow
def test_participant_page_runs_under_the_policy(browser, live_server, clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=["s1"], emotions=["sad"], seconds=1.0)
    study = create_study(kind="realism", systems=["full"], sentences=["s1"], emotions=["sad"])
    context = browser.new_context()
    page = context.new_page()
    violations = []
    page.on("console", lambda m: violations.append(m.text) if "Content Security Policy" in m.text else None)
    page.goto(f"{live_server.url}/s/{study.slug}/?PROLIFIC_PID=strict")
    page.locator("#consent-yes").click()
    start_items(page)
    page.locator("#choices button").first.wait_for()
    page.locator("video").first.wait_for()
    page.locator("#stimuli video").evaluate("v => v.play()")
    page.locator("#choices button:not([disabled])").first.wait_for(timeout=15000)
    page.keyboard.press("3")
    page.locator("#done:not([hidden])").wait_for()
    assert page.locator("#completion-code").inner_text() == "C-DONE"
    page.goto(f"{live_server.url}/admin/login/")
    page.locator("#id_username").wait_for()
    assert violations == []
    context.close()
