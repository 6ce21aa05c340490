"""Issue 21: a study of each kind set up entirely in the admin (no spec file), in Chromium: added
with its starting texts, its items generated from systems x sentences x emotions x conditions with
a preview of the counts, tried as a participant, opened, and played to the end by a participant on
a desktop and on a phone. Broken items and uploads are refused at save, beside the field."""

from __future__ import annotations

import pytest

from evalsite.participation.models import Session
from evalsite.studies.models import Item, Stimulus, Study
from evalsite.tasks import KINDS
from tests.e2e.participant import play_all, start_items, wait_for_new_item, wait_until_answerable
from tests.evalsite.factories import add_stimuli, add_trap

pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]
PASSWORD = "a-long-test-password"
PHONE = {"viewport": {"width": 390, "height": 844}, "device_scale_factor": 2, "is_mobile": True, "has_touch": True}


def sign_in(page, live_server, django_user_model, next_url="/admin/"):
    django_user_model.objects.create_superuser("curator", password=PASSWORD)
    page.goto(f"{live_server.url}/admin/login/?next={next_url}")
    page.fill("#id_username", "curator")
    page.fill("#id_password", PASSWORD)
    page.click("input[type=submit]")
    page.wait_for_url(f"{live_server.url}{next_url}")


def tick(page, name: str, values) -> None:
    for value in values:
        page.check(f"input[name={name}][value='{value}']")


def play_to_the_end(page) -> int:
    """Answer every item as an attentive participant, each after its clips played to the end:
    a trapping card as it asks (on the card's side, for a pair), the rest with the first choice.
    Returns how many items were answered."""
    cards = {s.public_id: s.trap_answer for s in Stimulus.objects.filter(role=Stimulus.Role.TRAP)}
    shown, answered = None, 0
    while (shown := wait_for_new_item(page, shown)) is not None:
        play_all(page)
        wait_until_answerable(page)
        choice = page.locator("#choices button").first
        for media in page.locator("#stimuli video, #stimuli audio").all():
            asked = next((answer for pid, answer in cards.items() if pid in media.get_attribute("src")), None)
            if asked is not None:
                value = media.get_attribute("data-slot") if asked == "first" else asked
                choice = page.locator(f"#choices button[data-value='{value}']")
        choice.click()
        answered += 1
    return answered


DESIGNS = {
    # kind: (systems, emotions, conditions, rated items, phone)
    "preference": (["base", "full"], ["happy"], ["av"], 2, False),
    "realism": (["base", "original"], ["happy"], ["av"], 4, True),
    "emotion": (["full"], ["happy", "sad"], ["video", "audio"], 8, False),
}


@pytest.mark.slow
@pytest.mark.parametrize("kind", list(DESIGNS))
def test_a_study_set_up_in_the_admin_is_played_to_the_end(
    kind, page, browser, live_server, django_user_model, clip_library, media_root, screenshot_dir
):
    systems, emotions, conditions, rated, phone = DESIGNS[kind]
    add_stimuli(
        clip_library,
        systems=["base", "full", "original"],
        sentences=["practice", "s1", "s2"],
        emotions=["happy", "sad"],
        modalities=["av", "video", "audio"],
        seconds=0.5,
    )
    for condition in conditions:
        add_trap(clip_library, system="attention-cards", answer=KINDS[kind].card_answer(), modality=condition)
    sign_in(page, live_server, django_user_model, "/admin/studies/study/add/")

    # 1. The study: its kind brings its instructions; consent and codes are there already.
    page.fill("#id_slug", f"admin-{kind}")
    page.fill("#id_title", f"A {kind} study made in the admin")
    page.select_option("#id_kind", kind)
    assert page.input_value("#id_instructions") == KINDS[kind].instructions
    assert page.input_value("#id_consent_text").startswith("This study is part of research")
    assert not page.is_checked("#id_is_open")
    page.select_option("#id_platform", "generic")
    page.fill("#id_items_per_participant", "20")
    page.click("input[name=_save]")

    # 2. Its items, previewed and then generated.
    page.wait_for_url(f"{live_server.url}/admin/studies/study/*/generate/")
    tick(page, "systems", systems)
    tick(page, "sentences", ["s1", "s2"])
    tick(page, "emotions", emotions)
    page.uncheck("input[name=conditions][value='av']")
    tick(page, "conditions", conditions)
    page.fill("#id_ratings_per_item", "3")
    page.select_option("#id_practice_sentence", "practice")
    page.check("#id_trapping_cards")
    with page.expect_navigation():
        page.click("input[name=_preview]")
    assert page.locator(".count-items").inner_text() == str(rated)
    assert page.locator(".count-ratings").inner_text().startswith(str(3 * rated))
    assert not page.locator("ul.problems").count(), page.locator("ul.problems").inner_text()
    page.screenshot(path=str(screenshot_dir / f"admin-generate-{kind}.png"), full_page=True)
    page.click("input[name=_generate]")
    page.wait_for_url(f"{live_server.url}/admin/studies/study/*/change/")
    assert f"{rated + 1 + len(conditions)} items made" in page.locator(".messagelist").inner_text()
    study = Study.objects.get(slug=f"admin-{kind}")
    assert study.items.filter(role=Item.Role.TEST).count() == rated
    link = page.input_value("#participant-link")
    assert link == f"{live_server.url}/s/{study.slug}/?participant=PARTICIPANT_ID"
    page.screenshot(path=str(screenshot_dir / f"admin-study-{kind}.png"))

    # 3. Tried as a participant, in a copy: nothing lands in the study.
    if kind == "preference":
        with page.expect_popup() as opened:
            page.click("button.try-link")
        trial = opened.value
        trial.click("#consent-yes")
        start_items(trial)
        assert play_to_the_end(trial) == rated + 2  # the practice and the card too
        assert trial.locator("#completion-code").inner_text() == study.code_completed
        trial.close()
        assert not study.sessions.exists() and Study.objects.get(dry_run_of=study).sessions.count() == 1

    # 4. Opened, and taken by a participant from the platform's link.
    page.check("#id_is_open")
    with page.expect_navigation():
        page.click("input[name=_continue]")
    assert "was changed successfully" in page.locator(".messagelist").inner_text()
    context = browser.new_context(**(PHONE if phone else {"viewport": {"width": 1280, "height": 800}}), bypass_csp=True)
    participant = context.new_page()
    participant.goto(link.replace("PARTICIPANT_ID", f"worker-{kind}"))
    participant.click("#consent-yes")
    start_items(participant)
    answered = play_to_the_end(participant)
    assert participant.locator("#completion-code").inner_text() == study.code_completed
    if phone:
        participant.screenshot(path=str(screenshot_dir / "admin-study-done-phone.png"))
    context.close()
    assert answered == study.items.count()
    session = Session.objects.get(study=study, participant_id=f"worker-{kind}")
    assert session.status == Session.Status.COMPLETED


def test_broken_items_and_uploads_are_refused_at_save_beside_the_field(
    page, live_server, django_user_model, clip_library, media_root, screenshot_dir, tmp_path
):
    made = add_stimuli(clip_library, systems=["base", "full"], sentences=["s1"], emotions=["happy", "sad"])
    stimuli = {(s.system.slug, s.emotion): s for s in made}
    card = add_trap(clip_library, system="attention-cards", answer="first")
    study = Study.objects.create(
        slug="by-hand", title="Items added by hand", kind="preference", consent_text="c", instructions="i",
        code_completed="A", code_failed_attention="B", code_no_consent="C",
    )  # fmt: skip
    change = f"/admin/studies/study/{study.pk}/change/"
    sign_in(page, live_server, django_user_model, change)

    def add_item(role, first, second=None, emotion=""):
        page.click(".add-row a")
        row = page.locator("tr.dynamic-items").last
        row.locator("select[name$=-role]").select_option(role)
        row.locator("input[name$=-first]").fill(str(first.pk))
        if second is not None:
            row.locator("input[name$=-second]").fill(str(second.pk))
        if emotion:
            row.locator("select[name$=-emotion]").select_option(emotion)
        row.locator("input[name$=-target_ratings]").fill("5")
        with page.expect_navigation():
            page.click("input[name=_continue]")
        return page.locator(".errorlist").all_inner_texts()

    # A stimulus paired with itself; a pair without its second; a gold item with no answer.
    for role, pair, field, refusal in [
        ("test", [stimuli["base", "happy"]] * 2, "second", "first stimulus again"),
        ("test", [stimuli["base", "happy"]], "second", "shows two stimuli"),
        ("gold", [stimuli["base", "happy"], stimuli["full", "happy"]], "expected", "answers that pass"),
    ]:
        page.goto(f"{live_server.url}{change}")
        errors = add_item(role, *pair)
        assert refusal in page.locator(f".field-{field} .errorlist").inner_text(), (role, errors)
    page.screenshot(path=str(screenshot_dir / "admin-item-refused.png"), full_page=True)
    assert not study.items.exists()
    # A trapping card left without its answer takes the card's own: it is kept, and passable.
    page.goto(f"{live_server.url}{change}")
    assert add_item("trap", card, stimuli["full", "happy"]) == []
    assert list(study.items.values_list("expected", flat=True)) == [["first"]]

    # An emotion item without its true emotion, and one contradicting its clip (made as happy).
    emotion = Study.objects.create(
        slug="emotions-by-hand", title="Emotion items by hand", kind="emotion", consent_text="c", instructions="i",
        code_completed="A", code_failed_attention="B", code_no_consent="C",
    )  # fmt: skip
    change = f"/admin/studies/study/{emotion.pk}/change/"
    for chosen, refusal in [("", "needs its true emotion"), ("sad", "made as happy, not sad")]:
        page.goto(f"{live_server.url}{change}")
        errors = add_item("test", stimuli["base", "happy"], emotion=chosen)
        assert refusal in page.locator(".field-emotion .errorlist").inner_text(), (chosen, errors)
    assert not emotion.items.exists()

    # An upload ffmpeg cannot read: refused with its reason, nothing stored.
    bad = tmp_path / "our clip.mp4"
    bad.write_bytes(b"not a video")
    page.goto(f"{live_server.url}/admin/studies/stimulus/add/")
    page.set_input_files("#id_upload", str(bad))
    page.select_option("#id_system", label="base")
    with page.expect_navigation():
        page.click("input[name=_save]")
    assert "not a media file ffmpeg can read" in page.locator(".field-upload .errorlist").inner_text()
    assert Stimulus.objects.count() == len(made) + 1


def test_the_set_up_pages_work_on_a_phone(browser, live_server, django_user_model, clip_library, media_root):
    """An admin on a 390 px phone: the item generation previews and the study page gives its link."""
    add_stimuli(clip_library, systems=["base", "full"], sentences=["s1"], emotions=["happy"])
    study = Study.objects.create(
        slug="on-the-go", title="Set up on a phone", kind="preference", consent_text="c", instructions="i",
        code_completed="A", code_failed_attention="B", code_no_consent="C", is_open=False,
    )  # fmt: skip
    context = browser.new_context(**PHONE, bypass_csp=True)
    page = context.new_page()
    sign_in(page, live_server, django_user_model, f"/admin/studies/study/{study.pk}/generate/")
    tick(page, "systems", ["base", "full"])
    tick(page, "sentences", ["s1"])
    tick(page, "emotions", ["happy"])
    with page.expect_navigation():
        page.click("input[name=_preview]")
    assert page.locator(".count-items").inner_text() == "1"
    with page.expect_navigation():
        page.click("input[name=_generate]")
    assert "1 item made" in page.locator(".messagelist").inner_text()
    assert page.locator("#participant-link").is_visible() and page.locator("button.try-link").is_visible()
    assert page.evaluate("document.documentElement.scrollWidth") <= 390 + 1, "the page scrolls sideways"
    context.close()
