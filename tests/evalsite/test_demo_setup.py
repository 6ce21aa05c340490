"""``make demo`` relies on demo_setup: migrate, a staff account with a generated password, links."""

import urllib.request

import pytest
from django.db import connection

from tests.evalsite.helpers import ROOT, manage


@pytest.mark.slow
def test_demo_setup_creates_admin_once_and_prints_urls(tmp_path):
    env = {"EVALSITE_VAR_DIR": str(tmp_path), "DJANGO_HTTPS": "0"}
    first = manage("demo_setup", env=env)
    assert first.returncode == 0, first.stderr
    password = (tmp_path / "admin-password").read_text().strip()
    assert (tmp_path / "admin-password").stat().st_mode & 0o777 == 0o600
    assert len(password) >= 12
    assert f"password: {password}" in first.stdout
    assert "http://127.0.0.1:8000/admin/" in first.stdout
    second = manage("demo_setup", env=env)
    assert second.returncode == 0, second.stderr
    assert f"password: {password}" in second.stdout
    check = manage(
        "shell",
        "-v",
        "0",
        "-c",
        # (authenticate() needs a request once django-axes guards the logins.)
        "from django.contrib.auth import get_user_model;"
        "u = get_user_model().objects.get(username='admin');"
        f"print(u.check_password('{password}') and u.is_staff, u.is_superuser)",
        env=env,
    )
    assert check.stdout.split() == ["True", "True"]


@pytest.mark.slow
def test_site_serves_admin_login_and_healthz_under_gunicorn(tmp_path, unused_tcp_port):
    import subprocess
    import sys
    import time

    env = {"EVALSITE_VAR_DIR": str(tmp_path), "DJANGO_HTTPS": "0"}
    assert manage("demo_setup", env=env).returncode == 0
    assert manage("collectstatic", "--noinput", env=env).returncode == 0
    import os

    server = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "gunicorn",
            "evalsite.wsgi",
            "--bind",
            f"127.0.0.1:{unused_tcp_port}",
            "--workers",
            "1",
        ],
        cwd=ROOT,
        env={**os.environ, **env},
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    try:
        base = f"http://127.0.0.1:{unused_tcp_port}"
        deadline = time.monotonic() + 30
        while True:
            try:
                health = urllib.request.urlopen(f"{base}/healthz", timeout=5)
                break
            except OSError:
                if time.monotonic() > deadline or server.poll() is not None:
                    raise
                time.sleep(0.2)
        assert health.status == 200
        login = urllib.request.urlopen(f"{base}/admin/login/", timeout=5)
        assert login.status == 200
        page = login.read().decode()
        assert "csrfmiddlewaretoken" in page
        # Static files come from whitenoise, not from Django's debug view.
        css = urllib.request.urlopen(f"{base}/static/admin/css/base.css", timeout=5)
        assert css.status == 200
    finally:
        server.terminate()
        server.wait(timeout=10)


@pytest.mark.slow
@pytest.mark.django_db
# The SQLite run builds the demo (and builds it again) in the fingerprint test.
@pytest.mark.skipif(
    connection.vendor == "sqlite", reason="checked on SQLite by tests/evalsite/security/test_fingerprints.py"
)
def test_demo_build_is_idempotent(small_corpus, small_voice, media_root):
    from evalsite.demo.build import demo_stimuli, demo_studies
    from evalsite.studies.models import Stimulus, Study

    voices = dict.fromkeys(("base", "decomp", "regions", "full"), small_voice)
    first = demo_stimuli(corpus_dir=small_corpus[0], voices=voices, size=64)
    n = Stimulus.objects.count()
    assert first["stimuli_made"] == n > 0
    demo_studies(first["sentences"])
    again = demo_stimuli(corpus_dir=small_corpus[0], voices=voices, size=64)
    demo_studies(again["sentences"])
    assert again["stimuli_made"] == 0 and Stimulus.objects.count() == n and Study.objects.count() == 3


def test_the_demo_keeps_to_three_held_out_sentences():
    """A default corpus of 30 sentences per emotion holds six sentences out; the demo's studies
    use the first three (one for practice), whatever the corpus's size."""
    from evalsite.demo.build import DEMO_SENTENCES, demo_sentences

    class Held:
        def __init__(self, texts):
            self.texts = texts

        def clips(self, kind, split):
            assert (kind, split) == ("speech", "test")
            return [{"text": text, "emotion": emotion} for text in self.texts for emotion in ("sad", "happy")]

    six = [f"Sentence {c}." for c in "FBDACE"]
    assert DEMO_SENTENCES == 3
    assert demo_sentences(Held(six)) == ["Sentence A.", "Sentence B.", "Sentence C."]
    assert demo_sentences(Held(six[:2])) == ["Sentence B.", "Sentence F."]
