"""Participants complete each study kind by clicking, in Chromium; must-watch is enforced."""

from __future__ import annotations

import pytest

from evalsite.participation.models import PlaybackEvent, Response, Session
from tests.e2e.participant import play_all, start_items, wait_for_new_item, wait_until_answerable
from tests.evalsite.factories import add_stimuli, create_study

pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]
EMOTIONS = ["neutral", "tender", "angry", "afraid", "happy", "sad"]


def answer_items(page, choose, screenshot=None, practice=False):
    """Play each item's clips, check the answers unlock only then, and click ``choose(index)``."""
    index, shown = 0, None
    while True:
        shown = wait_for_new_item(page, shown)
        if shown is None:
            return index
        buttons = page.locator("#choices button")
        assert buttons.count() > 0 and all(buttons.nth(i).is_disabled() for i in range(buttons.count()))
        play_all(page)
        wait_until_answerable(page)
        # Only the practice item (first, when the study has one) carries the badge.
        assert page.locator("#practice-badge").is_visible() == (practice and index == 0)
        if screenshot and index == 1:
            page.screenshot(path=str(screenshot), full_page=True)
        buttons.nth(choose(index)).click()
        index += 1


def enter(page, live_server, study, pid="p-browser"):
    page.goto(f"{live_server.url}/s/{study.slug}/?PROLIFIC_PID={pid}&STUDY_ID=st1&SESSION_ID=se1")
    page.click("#consent-yes")
    page.wait_for_selector("#instructions:not([hidden])")
    start_items(page)
    page.wait_for_selector("#task:not([hidden])")


@pytest.mark.slow
def test_preference_by_clicking(page, live_server, clip_library, media_root, screenshot_dir):
    add_stimuli(clip_library, systems=["base", "full"], sentences=["s0", "s1", "s2"], emotions=["happy"], seconds=1.0)
    study = create_study(
        kind="preference",
        title="Which talking face looks more natural?",
        systems=["base", "full"],
        sentences=["s1", "s2"],
        emotions=["happy"],
        practice={
            "first": {"system": "base", "sentence": "s0", "emotion": "happy"},
            "second": {"system": "full", "sentence": "s0", "emotion": "happy"},
        },
    )
    enter(page, live_server, study)
    answered = answer_items(page, lambda i: 2, screenshot=screenshot_dir / "task-preference.png", practice=True)
    assert answered == 3  # practice + 2
    assert page.locator("#completion-code").inner_text() == "C-DONE"
    assert (
        page.locator("#redirect-link").get_attribute("href")
        == "https://app.prolific.com/submissions/complete?cc=C-DONE"
    )
    session = Session.objects.get(participant_id="p-browser")
    assert session.status == Session.Status.COMPLETED
    assert session.platform == {"PROLIFIC_PID": "p-browser", "STUDY_ID": "st1", "SESSION_ID": "se1"}
    played = [r.played for r in Response.objects.all()]
    assert all(p["left"] >= 0.75 and p["right"] >= 0.75 for p in played), played
    assert set(Response.objects.values_list("answer", flat=True)) == {"right"}


@pytest.mark.slow
def test_realism_with_keyboard_and_generic_redirect(page, live_server, clip_library, media_root, screenshot_dir):
    add_stimuli(clip_library, systems=["full", "original"], sentences=["s1"], emotions=["neutral"], seconds=1.0)
    study = create_study(
        kind="realism",
        title="How real does it look?",
        systems=["full", "original"],
        sentences=["s1"],
        emotions=["neutral"],
        platform="generic",
        completion_url=f"{live_server.url}/healthz?code={{code}}",
    )
    page.goto(f"{live_server.url}/s/{study.slug}/?participant=worker-7")
    page.click("#consent-yes")
    start_items(page)
    shown = None
    for i in range(2):
        shown = wait_for_new_item(page, shown)
        page.keyboard.press("4")  # locked: nothing happens
        assert Response.objects.count() == i
        play_all(page)
        wait_until_answerable(page)
        if i == 0:
            page.screenshot(path=str(screenshot_dir / "task-realism.png"), full_page=True)
            page.locator("#choices button[data-value='4']").click()
        else:
            page.keyboard.press("4")
    page.wait_for_selector("#done:not([hidden])")
    assert page.locator("#completion-code").inner_text() == "C-DONE"
    page.wait_for_url(f"{live_server.url}/healthz?code=C-DONE", timeout=10000)
    assert sorted(Response.objects.values_list("answer", flat=True)) == ["4", "4"]


@pytest.mark.slow
def test_emotion_recognition_audio_and_video(page, live_server, clip_library, media_root, screenshot_dir):
    add_stimuli(
        clip_library,
        systems=["full"],
        sentences=["s1"],
        emotions=["sad", "happy"],
        modalities=["video", "audio"],
        seconds=1.0,
    )
    study = create_study(
        kind="emotion",
        title="Which emotion?",
        systems=["full"],
        sentences=["s1"],
        emotions=["sad", "happy"],
        conditions=["video", "audio"],
    )
    enter(page, live_server, study)
    answered = answer_items(page, lambda i: 5, screenshot=screenshot_dir / "task-emotion.png")
    assert answered == 4
    assert set(Response.objects.values_list("canonical", flat=True)) == {"sad"}
    assert not PlaybackEvent.objects.filter(event="error").exists()


def test_consent_page_and_declining(page, live_server, clip_library, media_root, screenshot_dir):
    add_stimuli(clip_library, systems=["full"], sentences=["s1"], emotions=["sad"], seconds=1.0)
    study = create_study(
        kind="realism", title="How real does it look?", systems=["full"], sentences=["s1"], emotions=["sad"]
    )
    page.goto(f"{live_server.url}/s/{study.slug}/?PROLIFIC_PID=shy")
    page.wait_for_selector("#consent:not([hidden])")
    page.screenshot(path=str(screenshot_dir / "task-consent.png"), full_page=True)
    page.click("#consent-no")
    page.wait_for_selector("#done:not([hidden])")
    assert page.locator("#completion-code").inner_text() == "C-NOCON"
    assert Session.objects.get(participant_id="shy").status == Session.Status.NO_CONSENT


@pytest.mark.slow
def test_a_reload_resumes_the_session(page, live_server, clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=["s1", "s2"], emotions=["sad"], seconds=1.0)
    study = create_study(kind="realism", systems=["full"], sentences=["s1", "s2"], emotions=["sad"])
    enter(page, live_server, study, pid="reloader")
    page.wait_for_function("document.querySelectorAll('#choices button').length == 5")
    play_all(page)
    wait_until_answerable(page)
    page.keyboard.press("2")
    page.wait_for_function("document.querySelector('.progress-text').textContent.startsWith('1 of')")
    page.reload()
    page.wait_for_selector("#task:not([hidden])")
    assert "continuing where you left off" in page.locator("#status").inner_text()
    assert page.locator(".progress-text").inner_text().startswith("1 of 2")
    assert Session.objects.count() == 1


def test_another_browser_needs_the_resume_code(page, browser, live_server, clip_library, media_root, screenshot_dir):
    add_stimuli(clip_library, systems=["full"], sentences=["s1", "s2"], emotions=["sad"], seconds=1.0)
    study = create_study(kind="realism", systems=["full"], sentences=["s1", "s2"], emotions=["sad"])
    url = f"{live_server.url}/s/{study.slug}/?participant=two-devices"  # no per-submission id
    page.goto(url)
    page.click("#consent-yes")
    page.wait_for_selector("#instructions:not([hidden])")
    code = page.locator("#resume-code").inner_text()
    assert page.locator("#resume-note").is_visible() and len(code) == 11
    phone = browser.new_context(viewport={"width": 390, "height": 844}, is_mobile=True, has_touch=True, bypass_csp=True)
    other = phone.new_page()
    other.goto(url)
    other.click("#consent-yes")
    other.wait_for_selector("#elsewhere:not([hidden])")  # the participant id alone is not enough
    other.fill("#resume-input", "WRONG-CODE1")
    other.click("#resume-form button")
    other.wait_for_function("document.querySelector('#status').textContent.includes('does not match')")
    other.screenshot(path=str(screenshot_dir / "resume-elsewhere-phone.png"), full_page=True)
    other.fill("#resume-input", code.lower())
    other.click("#resume-form button")
    other.wait_for_selector("#task:not([hidden])")
    assert other.locator("#resume-code").inner_text() == code
    assert Session.objects.count() == 1
    phone.close()


def test_phone_layout(browser, live_server, clip_library, media_root, screenshot_dir):
    add_stimuli(clip_library, systems=["base", "full"], sentences=["s1"], emotions=["happy"], seconds=1.0)
    study = create_study(
        kind="preference",
        title="Which looks more natural?",
        systems=["base", "full"],
        sentences=["s1"],
        emotions=["happy"],
    )
    context = browser.new_context(
        viewport={"width": 390, "height": 844}, device_scale_factor=2, is_mobile=True, has_touch=True, bypass_csp=True
    )
    page = context.new_page()
    enter(page, live_server, study, pid="phone")
    page.wait_for_function("document.querySelectorAll('#choices button').length == 3")
    width = page.evaluate("document.documentElement.scrollWidth")
    assert width <= 390, "the page scrolls sideways on a phone"
    page.screenshot(path=str(screenshot_dir / "task-preference-phone.png"), full_page=True)
    context.close()
