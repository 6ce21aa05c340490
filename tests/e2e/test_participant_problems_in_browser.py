"""A participant is never stranded, in Chromium on a desktop and a phone: every refusal the page
can meet stays on screen with a way forward, keys answer whatever has the focus, the 1-5 scale
fits one row of a phone, clips play at their own speed, and a stale tab is told the study moved
on (issue 21, items 5-7 and 10)."""

from __future__ import annotations

import json

import pytest

from evalsite.participation.models import Response
from tests.e2e.participant import play_all, start_items, wait_for_new_item, wait_until_answerable
from tests.evalsite.factories import add_stimuli, create_study

pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]

DESKTOP = {"viewport": {"width": 1280, "height": 800}}
PHONE = {"viewport": {"width": 390, "height": 844}, "is_mobile": True, "has_touch": True, "device_scale_factor": 2}


@pytest.fixture(params=["desktop", "phone"])
def device(request, browser):
    context = browser.new_context(bypass_csp=True, **(DESKTOP if request.param == "desktop" else PHONE))
    yield request.param, context
    context.close()


def realism_study(clip_library, sentences=("s1", "s2"), seconds=1.0):
    add_stimuli(clip_library, systems=["full"], sentences=list(sentences), emotions=["sad"], seconds=seconds)
    return create_study(
        kind="realism", title="How real?", systems=["full"], sentences=list(sentences), emotions=["sad"]
    )


def enter(page, live_server, study, pid):
    page.goto(f"{live_server.url}/s/{study.slug}/?participant={pid}")
    page.click("#consent-yes")
    page.wait_for_selector("#instructions:not([hidden])")
    start_items(page)
    page.wait_for_selector("#task:not([hidden])")
    page.wait_for_function("document.querySelectorAll('#choices button').length == 5")


def problem_actions(page) -> list[str]:
    page.wait_for_selector("#problem:not([hidden])")
    return page.locator("#problem-actions button").all_inner_texts()


def test_a_clip_skipped_through_is_refused_and_the_message_stays_until_the_participant_acts(
    device, live_server, clip_library, media_root, screenshot_dir
):
    name, context = device
    page = context.new_page()
    # A clip long enough that a jump to its end is a skip (the page counts steps under 1 s).
    enter(page, live_server, realism_study(clip_library, seconds=2.5), pid=f"skipper-{name}")
    page.wait_for_timeout(2700)  # longer than the clip: the refusal is for skipping, not speed
    page.evaluate(
        "document.querySelectorAll('#stimuli video').forEach(m => { m.currentTime = m.duration - 0.05; m.play(); })"
    )
    wait_until_answerable(page)
    page.locator("#choices button[data-value='3']").click()
    assert problem_actions(page) == ["Play again from the start"]
    assert "to the end" in page.locator("#problem-text").inner_text()
    page.wait_for_timeout(1500)  # nothing replaces it: no "You can answer now." over the refusal
    assert page.locator("#problem").is_visible()
    assert page.locator("#status").inner_text() == ""  # no hint that contradicts it
    assert all(page.locator("#choices button").nth(i).is_disabled() for i in range(5))
    page.screenshot(path=str(screenshot_dir / f"problem-not-watched-{name}.png"), full_page=True)
    assert Response.objects.count() == 0
    page.click("#problem-actions button")
    assert page.locator("#problem").is_hidden()
    wait_until_answerable(page, timeout=10000)  # the clip played again from the start
    page.locator("#choices button[data-value='3']").click()
    page.wait_for_function("document.querySelector('.progress-text').textContent.startsWith('1 of')")
    assert list(Response.objects.values_list("answer", flat=True)) == ["3"]


def test_keys_answer_after_the_players_own_controls_were_used(page, live_server, clip_library, media_root):
    enter(page, live_server, realism_study(clip_library), pid="keys")
    play_all(page)
    wait_until_answerable(page)
    page.locator("#stimuli video").focus()  # as after clicking the player's play button
    assert page.evaluate("document.activeElement.tagName") == "VIDEO"
    page.keyboard.press("4")
    page.wait_for_function("document.querySelector('.progress-text').textContent.startsWith('1 of')")
    assert list(Response.objects.values_list("answer", flat=True)) == ["4"]


@pytest.mark.parametrize("width", [360, 390])
def test_a_phone_shows_the_scale_in_one_row_without_key_hints(
    browser, live_server, clip_library, media_root, screenshot_dir, width
):
    context = browser.new_context(bypass_csp=True, **{**PHONE, "viewport": {"width": width, "height": 760}})
    page = context.new_page()
    enter(page, live_server, realism_study(clip_library), pid=f"phone-{width}")
    boxes = [page.locator("#choices button").nth(i).bounding_box() for i in range(5)]
    assert max(b["y"] for b in boxes) - min(b["y"] for b in boxes) < 2  # one row
    assert min(b["x"] for b in boxes) >= 0 and max(b["x"] + b["width"] for b in boxes) <= width
    assert all(b["height"] >= 40 for b in boxes)  # still a finger's target
    assert page.locator("#choices kbd").first.is_hidden()
    assert page.locator("#choices button").first.get_attribute("aria-keyshortcuts") is None
    page.screenshot(path=str(screenshot_dir / f"task-realism-phone-{width}.png"), full_page=True)
    context.close()


def test_clips_play_at_their_own_speed(page, live_server, clip_library, media_root):
    enter(page, live_server, realism_study(clip_library), pid="fast")
    page.evaluate("document.querySelector('#stimuli video').playbackRate = 2")
    page.wait_for_function("document.querySelector('#stimuli video').playbackRate === 1")


def test_a_stale_tab_is_told_the_study_moved_on(browser, live_server, clip_library, media_root):
    context = browser.new_context(bypass_csp=True, **DESKTOP)  # two tabs share the browser's storage
    first, second = context.new_page(), context.new_page()
    study = realism_study(clip_library)
    enter(first, live_server, study, pid="two-tabs")
    second.goto(f"{live_server.url}/s/{study.slug}/?participant=two-tabs")
    second.wait_for_selector("#task:not([hidden])")
    stale = second.locator("#task").get_attribute("data-item")
    assert stale == first.locator("#task").get_attribute("data-item")
    for page in (first, second):
        play_all(page)
        wait_until_answerable(page)
    first.keyboard.press("2")
    wait_for_new_item(first, stale)
    second.locator("#choices button[data-value='5']").click()
    assert problem_actions(second) == ["Continue"]
    assert "moved on" in second.locator("#problem-text").inner_text()
    second.click("#problem-actions button")
    assert wait_for_new_item(second, stale) == first.locator("#task").get_attribute("data-item")
    assert list(Response.objects.values_list("answer", flat=True)) == ["2"]  # the first answer stands
    context.close()


# Every refusal the participant API gives on an answer or on start (docs/participant-api.md), and
# what the page must offer: the first action's label.
ANSWER_REFUSALS = [
    (409, "not_watched", "Play again from the start"),
    (409, "answered_too_soon", "Answer again"),
    (409, "already_answered", "Continue"),
    (409, "out_of_order", "Continue"),
    (409, "item_not_assigned", "Continue"),
    (409, "reservation_expired", "Continue"),
    (409, "session_finished", "Show my code"),
    (409, "invalid_answer", "Try again"),
    (400, "invalid_played", "Try again"),
    (400, "malformed_json", "Try again"),
    (404, "unknown_session", "Start again"),
    (429, "rate_limited", "Try again"),
    (413, "payload_too_large", "Try again"),
    (500, "internal", "Try again"),
]


def refusal(status: int, code: str):
    """A route handler that answers as the API refuses: ``status`` with its JSON error body."""
    body = json.dumps({"error": code, "message": f"refused: {code}"})
    return lambda route: route.fulfill(status=status, body=body, content_type="application/json")


def test_every_refusal_of_an_answer_is_shown_with_a_way_forward(page, live_server, clip_library, media_root):
    enter(page, live_server, realism_study(clip_library), pid="refused")
    play_all(page)
    wait_until_answerable(page)
    for status, code, action in ANSWER_REFUSALS:
        page.route("**/api/v1/sessions/*/responses", refusal(status, code))
        page.evaluate("document.querySelectorAll('#choices button').forEach(b => b.disabled = false)")
        page.locator("#choices button[data-value='1']").click()
        actions = problem_actions(page)
        assert actions[0] == action, code
        assert page.locator("#problem-text").inner_text().strip(), code
        assert page.locator("#problem-actions button").first.is_enabled(), code
        page.unroute("**/api/v1/sessions/*/responses")
        page.evaluate("document.querySelector('#problem').hidden = true")
    assert Response.objects.count() == 0
    # And "Try again" after a server error sends the answer again, for real this time.
    page.route("**/api/v1/sessions/*/responses", refusal(500, "internal"))
    page.evaluate("document.querySelectorAll('#choices button').forEach(b => b.disabled = false)")
    page.locator("#choices button[data-value='4']").click()
    assert problem_actions(page) == ["Try again", "Reload the page"]
    page.unroute("**/api/v1/sessions/*/responses")
    page.click("#problem-actions button >> text=Try again")
    page.wait_for_function("document.querySelector('.progress-text').textContent.startsWith('1 of')")
    assert list(Response.objects.values_list("answer", flat=True)) == ["4"]


@pytest.mark.parametrize(
    ("status", "code"),
    [
        (409, "study_closed"),
        (409, "study_full"),
        (409, "already_participated"),
        (429, "rate_limited"),
        (400, "invalid_platform"),
    ],
)
def test_a_refused_start_is_shown_with_a_way_forward(page, live_server, clip_library, media_root, status, code):
    study = realism_study(clip_library, sentences=("s1",))
    page.route("**/api/v1/studies/*/sessions", refusal(status, code))
    page.goto(f"{live_server.url}/s/{study.slug}/?participant=refused-start")
    page.click("#consent-yes")
    actions = problem_actions(page)
    assert actions and page.locator("#problem-actions button").first.is_enabled()
    assert page.locator("#problem-text").inner_text().strip()


def test_a_finished_participant_who_comes_back_sees_their_code_again(browser, live_server, clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=["s1"], emotions=["sad"], seconds=1.0)
    study = create_study(
        kind="realism",
        systems=["full"],
        sentences=["s1"],
        emotions=["sad"],
        platform="generic",
        completion_url=f"{live_server.url}/healthz?code={{code}}",
    )
    context = browser.new_context(bypass_csp=True, **DESKTOP)
    page = context.new_page()
    enter(page, live_server, study, pid="returner")
    play_all(page)
    wait_until_answerable(page)
    page.keyboard.press("3")
    page.wait_for_url(f"{live_server.url}/healthz?code=C-DONE", timeout=10000)
    # The link again, in the same browser: the code and the redirect, not the consent page.
    page.goto(f"{live_server.url}/s/{study.slug}/?participant=returner")
    page.wait_for_selector("#done:not([hidden])")
    assert page.locator("#completion-code").inner_text() == "C-DONE"
    assert page.locator("#consent").is_hidden() and page.locator("#problem").is_hidden()
    assert page.locator("#redirect-link").get_attribute("href") == f"{live_server.url}/healthz?code=C-DONE"
    # Another browser has only the id: it is told how to get the code, and the resume code does it.
    other = browser.new_context(bypass_csp=True, **PHONE).new_page()
    other.goto(f"{live_server.url}/s/{study.slug}/?participant=returner")
    other.click("#consent-yes")
    assert problem_actions(other) == ["Enter my resume code"]
    assert "resume code" in other.locator("#problem-text").inner_text()
    other.click("#problem-actions button")
    from evalsite.participation import resume
    from evalsite.participation.models import Session

    other.fill("#resume-input", resume.resume_code(Session.objects.get(participant_id="returner").token))
    other.click("#resume-form button")
    other.wait_for_selector("#done:not([hidden])")
    assert other.locator("#completion-code").inner_text() == "C-DONE"
    assert Session.objects.filter(participant_id="returner").count() == 1
    other.context.close()
    context.close()


def test_failed_checks_end_on_a_page_of_their_own(page, live_server, clip_library, media_root, screenshot_dir):
    """The server's outcome (tested in tests/evalsite) is given here at the boundary, to see the
    page the participant gets for it."""
    enter(page, live_server, realism_study(clip_library, sentences=("s1",)), pid="careless")
    body = json.dumps({"completion_code": "C-FAIL", "redirect_url": "", "outcome": "failed_attention"})
    page.route(
        "**/api/v1/sessions/*/complete",
        lambda route: route.fulfill(status=200, body=body, content_type="application/json"),
    )
    play_all(page)
    wait_until_answerable(page)
    page.keyboard.press("2")
    page.wait_for_selector("#done:not([hidden])")
    assert page.locator("#done-heading").inner_text() == "Your answers cannot be used"
    assert "done-other" in page.locator("#done").get_attribute("class")
    assert page.locator("#completion-code").inner_text() == "C-FAIL"
    page.screenshot(path=str(screenshot_dir / "done-failed-attention.png"), full_page=True)


def test_the_practice_item_ends_with_feedback_and_is_not_counted(
    page, live_server, clip_library, media_root, screenshot_dir
):
    add_stimuli(
        clip_library, systems=["full"], sentences=["s1", "s2"], emotions=["sad"], modalities=["audio"], seconds=1.0
    )
    study = create_study(
        kind="emotion",
        systems=["full"],
        sentences=["s2"],
        emotions=["sad"],
        conditions=["audio"],
        practice={"first": {"system": "full", "sentence": "s1", "emotion": "sad", "modality": "audio"}},
    )
    page.goto(f"{live_server.url}/s/{study.slug}/?participant=practiser")
    page.click("#consent-yes")
    page.wait_for_selector("#instructions:not([hidden])")
    assert "The first item is a practice item" in page.locator("#briefing").inner_text()
    assert "headphones" in page.locator("#briefing").inner_text()
    start_items(page)
    page.wait_for_selector("#task:not([hidden])")
    practice = page.locator("#task").get_attribute("data-item")
    assert page.locator("#practice-badge").is_visible()
    play_all(page)
    wait_until_answerable(page)
    page.keyboard.press("2")
    page.wait_for_selector("#feedback:not([hidden])")
    assert "The speaker meant to sound sad." in page.locator("#feedback-text").inner_text()
    assert page.locator("#task").get_attribute("data-item") == practice  # waits for the participant
    page.screenshot(path=str(screenshot_dir / "practice-feedback.png"), full_page=True)
    page.click("#feedback-continue")
    page.wait_for_function("prev => document.querySelector('#task').dataset.item !== prev", arg=practice)
    assert page.locator("#feedback").is_hidden() and page.locator("#practice-badge").is_hidden()
    assert page.locator(".progress-text").inner_text().startswith("0 of 1")


def test_a_study_with_sound_starts_with_a_sound_check(page, live_server, clip_library, media_root, screenshot_dir):
    add_stimuli(clip_library, systems=["full"], sentences=["s1"], emotions=["sad"], seconds=1.0)  # with audio
    study = create_study(kind="realism", systems=["full"], sentences=["s1"], emotions=["sad"])
    page.goto(f"{live_server.url}/s/{study.slug}/?participant=listener")
    page.click("#consent-yes")
    page.click("#start")
    page.wait_for_selector("#sound-check:not([hidden])")
    audio = page.locator("#sound-check-audio")
    heard = audio.get_attribute("data-digit")
    assert audio.get_attribute("src").endswith(f"/sound/{heard}.m4a")
    page.evaluate("document.querySelector('#sound-check-audio').play()")
    page.wait_for_function("document.querySelector('#sound-check-audio').ended", timeout=10000)  # it plays
    wrong = "1" if heard != "1" else "2"
    page.click(f"#sound-check-choices button[data-digit='{wrong}']")
    assert "not the number" in page.locator("#sound-check-result").inner_text()
    assert page.locator("#sound-check").is_visible() and page.locator("#task").is_hidden()
    again = audio.get_attribute("data-digit")
    assert again != heard  # another number, so a guess does not stay right
    page.screenshot(path=str(screenshot_dir / "sound-check.png"), full_page=True)
    page.click(f"#sound-check-choices button[data-digit='{again}']")
    page.wait_for_selector("#task:not([hidden])")


def test_a_silent_study_has_no_sound_check(page, live_server, clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=["s1"], emotions=["sad"], modalities=["video"], seconds=1.0)
    study = create_study(kind="realism", systems=["full"], sentences=["s1"], emotions=["sad"], conditions=["video"])
    page.goto(f"{live_server.url}/s/{study.slug}/?participant=silent")
    page.click("#consent-yes")
    page.click("#start")
    page.wait_for_selector("#task:not([hidden])")
    assert page.locator("#sound-check").is_hidden()


def test_refusals_of_next_and_complete_are_shown_with_a_way_forward_and_events_never_block(
    page, live_server, clip_library, media_root
):
    """The other requests the page makes: fetching the next item (on Start, on Continue, after a
    reload) and completing. Each refusal stays with its next step, and taking that step goes on;
    a failing playback log (events) is never the participant's problem."""
    study = realism_study(clip_library, sentences=("s1",))
    page.route("**/api/v1/sessions/*/events", refusal(500, "internal"))
    page.goto(f"{live_server.url}/s/{study.slug}/?participant=walker")
    page.click("#consent-yes")
    page.wait_for_selector("#instructions:not([hidden])")
    steps = [
        ("next", 429, "rate_limited", ["Try again"]),
        ("next", 500, "internal", ["Try again", "Reload the page"]),
        ("next", 409, "session_finished", ["Show my code"]),
        ("complete", 404, "unknown_session", ["Start again"]),
    ]
    page.route("**/api/v1/sessions/*/next", refusal(429, "rate_limited"))
    page.click("#start")
    page.locator("#sound-check:not([hidden])").wait_for()  # the sound check, then the first item
    digit = page.locator("#sound-check-audio").get_attribute("data-digit")
    page.click(f"#sound-check-choices button[data-digit='{digit}']")
    for n, (endpoint, _status, code, actions) in enumerate(steps):
        assert problem_actions(page) == actions, code
        assert page.locator("#problem-text").inner_text().strip(), code
        assert page.locator("#choices button").count() == 0 or page.locator("#task").is_hidden()
        page.unroute(f"**/api/v1/sessions/*/{endpoint}")
        if n + 1 < len(steps):
            following = steps[n + 1]
            page.route(f"**/api/v1/sessions/*/{following[0]}", refusal(following[1], following[2]))
            page.locator("#problem-actions button").first.click()
    # "Start again" forgets the session here and reloads: the browser's key brings it back.
    page.locator("#problem-actions button").first.click()
    page.click("#consent-yes")
    page.locator("#task:not([hidden]), #instructions:not([hidden])").first.wait_for()
    if page.locator("#instructions").is_visible():
        start_items(page)
    page.wait_for_function("document.querySelectorAll('#choices button').length == 5")
    play_all(page)
    wait_until_answerable(page)
    assert page.locator("#problem").is_hidden()  # the refused playback log did not get in the way
    page.route("**/api/v1/sessions/*/complete", refusal(500, "internal"))
    page.locator("#choices button[data-value='3']").click()
    assert problem_actions(page) == ["Try again", "Reload the page"]
    page.unroute("**/api/v1/sessions/*/complete")
    page.locator("#problem-actions button").first.click()
    page.wait_for_selector("#done:not([hidden])")
    assert page.locator("#completion-code").inner_text() == "C-DONE"
    assert list(Response.objects.values_list("answer", flat=True)) == ["3"]
