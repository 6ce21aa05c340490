"""Playing a participant in the browser: shared by the browser tests."""

from __future__ import annotations


def play_all(page):
    page.evaluate("document.querySelectorAll('#stimuli video, #stimuli audio').forEach(m => m.play())")


def wait_for_new_item(page, previous: str | None, timeout: float = 30000) -> str | None:
    """Wait until the page shows an item other than ``previous`` (its id), or the completion;
    the practice item's feedback on the way is read and continued from, as a participant does."""
    condition = (
        "prev => !document.querySelector('#done').hidden || !document.querySelector('#feedback').hidden || "
        "(!document.querySelector('#task').hidden && document.querySelector('#task').dataset.item !== prev)"
    )
    page.wait_for_function(condition, arg=previous or "", timeout=timeout)
    if page.locator("#feedback").is_visible():
        assert page.locator("#feedback-text").inner_text().startswith("That was the practice item")
        page.click("#feedback-continue")
        page.wait_for_function(condition, arg=previous or "", timeout=timeout)
    return None if page.locator("#done").is_visible() else page.locator("#task").get_attribute("data-item")


def wait_until_answerable(page, timeout: float = 15000) -> None:
    """Wait until every answer button is enabled (all clips have played to the end)."""
    page.wait_for_function("[...document.querySelectorAll('#choices button')].every(b => !b.disabled)", timeout=timeout)


def start_items(page) -> None:
    """Click Start and, for a study with sound, pass the sound check as a participant who hears
    the number does (locators only: the page's Content Security Policy forbids evaluated strings)."""
    page.click("#start")
    page.locator("#task:not([hidden]), #sound-check:not([hidden])").first.wait_for()
    if page.locator("#sound-check").is_visible():
        digit = page.locator("#sound-check-audio").get_attribute("data-digit")
        page.click(f"#sound-check-choices button[data-digit='{digit}']")
        page.locator("#task:not([hidden])").wait_for()
