"""Security: staff-only pages, password guessing, CSRF, headers and CSP, no system names leaked."""

from __future__ import annotations

import pytest
from django.test import Client

from tests.evalsite.factories import bare_stimuli, create_study

pytestmark = pytest.mark.django_db


@pytest.fixture
def study():
    bare_stimuli(systems=["base", "full"], sentences=["a"], emotions=["happy"])
    return create_study(kind="preference", systems=["base", "full"], sentences=["a"], emotions=["happy"])


@pytest.mark.parametrize(
    "path", ["/admin/", "/admin/studies/study/", "/studies/{slug}/results/", "/studies/{slug}/design/"]
)
def test_staff_pages_need_a_staff_login(client, django_user_model, study, path):
    url = path.format(slug=study.slug)
    assert client.get(url).status_code == 302
    client.force_login(django_user_model.objects.create_user("p", password="a-long-test-password"))  # not staff
    assert client.get(url).status_code == 302


@pytest.mark.parametrize("suffix", ["results.json", "results.csv", "responses.csv", "figures/preference.png"])
def test_data_urls_refuse_with_json_403(client, study, suffix):
    answer = client.get(f"/studies/{study.slug}/{suffix}")
    assert answer.status_code == 403 and answer.json()["error"] == "staff_only"


@pytest.mark.slow
def test_password_guessing_is_locked_out(django_user_model):
    django_user_model.objects.create_user("curator", password="the-right-password-1", is_staff=True)
    client = Client()
    statuses = [
        client.post("/admin/login/", {"username": "curator", "password": "wrong"}).status_code for _ in range(5)
    ]
    # Four ordinary refusals; the fifth failure locks the pair out.
    assert statuses == [200, 200, 200, 200, 429]
    locked = client.post("/admin/login/", {"username": "curator", "password": "the-right-password-1"})
    # Locked out: even the right password is refused now (django-axes answers 429).
    assert locked.status_code == 429
    assert "_auth_user_id" not in client.session


@pytest.mark.slow
def test_a_correct_login_resets_the_count(django_user_model):
    django_user_model.objects.create_user("curator", password="the-right-password-1", is_staff=True)
    client = Client()
    for _ in range(3):
        client.post("/admin/login/", {"username": "curator", "password": "wrong"})
    assert client.post("/admin/login/", {"username": "curator", "password": "the-right-password-1"}).status_code == 302


def test_forms_need_csrf(django_user_model, study):
    client = Client(enforce_csrf_checks=True)
    client.force_login(django_user_model.objects.create_user("s", password="a-long-test-password", is_staff=True))
    answer = client.post(f"/studies/{study.slug}/design/", {"raters": "2", "behaviour": "{}"})
    assert answer.status_code == 403
    assert not type(study).objects.filter(slug__contains="dry-run").exists()
    login = Client(enforce_csrf_checks=True).post(
        "/admin/login/", {"username": "s", "password": "a-long-test-password"}
    )
    assert login.status_code == 403


@pytest.mark.parametrize("path", ["/s/{slug}/?PROLIFIC_PID=x", "/admin/login/", "/api/v1/openapi.json", "/healthz"])
def test_security_headers(client, study, path):
    answer = client.get(path.format(slug=study.slug))
    csp = answer["Content-Security-Policy"]
    assert (
        "default-src 'self'" in csp
        and "script-src 'self'" in csp
        and "'unsafe-inline'" not in csp.split("script-src")[1].split(";")[0]
    )
    assert "frame-ancestors 'none'" in csp
    assert answer["X-Frame-Options"] == "DENY"
    assert answer["X-Content-Type-Options"] == "nosniff"
    assert answer["Referrer-Policy"] == "same-origin"
    assert "camera=()" in answer["Permissions-Policy"]


def test_the_participant_page_has_no_inline_script(client, study):
    import re

    page = client.get(f"/s/{study.slug}/?PROLIFIC_PID=x").content.decode()
    scripts = re.findall(r"<script([^>]*)>", page)
    assert scripts
    for attributes in scripts:
        assert "src=" in attributes or 'type="application/json"' in attributes, attributes
