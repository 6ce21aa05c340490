"""A staff member signs in to the admin in Chromium."""

import pytest

pytestmark = [pytest.mark.browser, pytest.mark.django_db(transaction=True)]


@pytest.mark.slow
def test_staff_signs_in_to_admin(page, live_server, django_user_model, screenshot_dir):
    django_user_model.objects.create_user("curator", password="a-long-test-password", is_staff=True)
    page.goto(f"{live_server.url}/admin/login/")
    assert "Log in" in page.title()
    page.fill("#id_username", "curator")
    page.fill("#id_password", "a-long-test-password")
    page.click("input[type=submit]")
    page.wait_for_url(f"{live_server.url}/admin/")
    assert page.locator("#site-name").inner_text() == "Expressive VTTS — study administration"
    assert page.locator("h1").first.inner_text() == "Studies, stimuli and results"
    page.screenshot(path=str(screenshot_dir / "admin-index.png"))


def test_wrong_password_is_refused(page, live_server, django_user_model):
    django_user_model.objects.create_user("curator", password="a-long-test-password", is_staff=True)
    page.goto(f"{live_server.url}/admin/login/")
    page.fill("#id_username", "curator")
    page.fill("#id_password", "not-the-password")
    page.click("input[type=submit]")
    assert "Please enter the correct username and password" in page.locator(".errornote").inner_text()
    assert page.url.startswith(f"{live_server.url}/admin/login/")
