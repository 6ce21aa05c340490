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


def test_the_study_form_swaps_instructions_under_the_policy(browser, live_server, django_user_model):
    """The admin's study form brings each kind's starting instructions with its own script (a
    static file and a JSON block), which the enforced policy allows."""
    from evalsite.tasks import KINDS

    django_user_model.objects.create_superuser("curator", password="a-long-test-password")
    context = browser.new_context()
    page = context.new_page()
    violations = []
    page.on("console", lambda m: violations.append(m.text) if "Content Security Policy" in m.text else None)
    page.goto(f"{live_server.url}/admin/login/?next=/admin/studies/study/add/")
    page.fill("#id_username", "curator")
    page.fill("#id_password", "a-long-test-password")
    page.click("input[type=submit]")
    page.wait_for_url(f"{live_server.url}/admin/studies/study/add/")
    page.select_option("#id_kind", "emotion")
    assert page.input_value("#id_instructions") == KINDS["emotion"].instructions
    page.fill("#id_instructions", "Our own words.")
    page.select_option("#id_kind", "realism")
    assert page.input_value("#id_instructions") == "Our own words."  # edited text stays
    assert violations == []
    context.close()
