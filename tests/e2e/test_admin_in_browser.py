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


def test_a_stopping_rule_is_set_in_the_admin_and_a_bad_one_explained(page, live_server, django_user_model):
    from evalsite.studies.models import Study
    from tests.evalsite.factories import bare_stimuli, create_study

    bare_stimuli(systems=["base", "full"], sentences=["a"], emotions=["happy"])
    study = create_study(kind="preference", systems=["base", "full"], sentences=["a"], emotions=["happy"])
    django_user_model.objects.create_superuser("curator", password="a-long-test-password")
    page.goto(f"{live_server.url}/admin/login/?next=/admin/studies/study/{study.pk}/change/")
    page.fill("#id_username", "curator")
    page.fill("#id_password", "a-long-test-password")
    page.click("input[type=submit]")
    page.wait_for_url(f"{live_server.url}/admin/studies/study/{study.pk}/change/")
    assert page.locator("fieldset h2", has_text="Sequential stopping").count() == 1
    # "That narrow" without saying how narrow: refused, with the reason beside the field.
    page.select_option("#id_stopping_rule", "precision")
    page.click("input[name=_continue]")
    error = page.locator(".field-stopping_precision .errorlist")
    assert "give the half-width to reach" in error.inner_text()
    assert Study.objects.get(pk=study.pk).stopping_rule == "none"  # nothing saved
    page.fill("#id_stopping_precision", "0.05")
    page.check("#id_adaptive_assignment")
    page.click("input[name=_continue]")
    assert "was changed successfully" in page.locator(".messagelist").inner_text()
    saved = Study.objects.get(pk=study.pk)
    assert (saved.stopping_rule, saved.stopping_precision, saved.adaptive_assignment) == ("precision", 0.05, True)
