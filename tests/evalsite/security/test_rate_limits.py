"""Issue 22, item 2: nobody fills a study anonymously with a burst of made-up participants."""

from __future__ import annotations

import datetime as dt
import subprocess
import sys

import pytest
from django.utils import timezone

from evalsite.participation.models import Session, StartWindow
from tests.evalsite.factories import add_stimuli, create_study

pytestmark = pytest.mark.django_db


@pytest.fixture
def study(clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=["s1", "s2", "s3"], emotions=["neutral"])
    return create_study(kind="realism", systems=["full"], sentences=["s1", "s2", "s3"], emotions=["neutral"])


def _start(client, study, pid, address="203.0.113.7", **headers):
    body = {"participant_id": pid, "consent": True, "browser_key": pid}
    return client.post(
        f"/api/v1/studies/{study.slug}/sessions", body, content_type="application/json", REMOTE_ADDR=address, **headers
    )


def test_a_burst_from_one_address_is_cut_off_and_others_still_start(client, study, settings):
    settings.EVALSITE_STARTS_PER_ADDRESS = (5, 60)
    answers = [_start(client, study, f"bot-{k}") for k in range(8)]
    assert [a.status_code for a in answers] == [201] * 5 + [429] * 3
    refused = answers[-1]
    assert refused.json()["error"] == "rate_limited" and "at most 5 in 60 s" in refused.json()["message"]
    assert 1 <= int(refused["Retry-After"]) <= 60
    assert Session.objects.count() == 5  # the refused starts reserved nothing
    assert _start(client, study, "real", address="198.51.100.20").status_code == 201


def test_the_study_limit_holds_across_addresses(client, study, settings):
    settings.EVALSITE_STARTS_PER_STUDY = (3, 60)
    codes = [_start(client, study, f"p{k}", address=f"192.0.2.{k}").status_code for k in range(5)]
    assert codes == [201, 201, 201, 429, 429]


def test_a_new_window_starts_the_count_again_and_clears_the_old_one(client, study, settings):
    settings.EVALSITE_STARTS_PER_ADDRESS = (2, 60)
    past = timezone.now() - dt.timedelta(minutes=5)
    bucket = int(past.timestamp()) // 60
    StartWindow.objects.create(name="address:old", bucket=bucket, count=99)
    assert [_start(client, study, f"p{k}").status_code for k in range(3)] == [201, 201, 429]
    (row,) = StartWindow.objects.exclude(name="address:old")
    assert row.count == 3 and row.bucket == int(timezone.now().timestamp()) // 60
    assert StartWindow.objects.filter(name="address:old").exists()  # another key's windows stay


def test_a_study_s_new_window_clears_the_past_windows_of_addresses_gone_away(client, study, settings):
    settings.EVALSITE_STARTS_PER_ADDRESS = (30, 60)
    settings.EVALSITE_STARTS_PER_STUDY = (600, 60)
    now = int(timezone.now().timestamp()) // 60
    StartWindow.objects.create(name="address:gone", bucket=now - 10, count=3)
    StartWindow.objects.create(name="address:here", bucket=now + 1, count=3)  # current, even past a minute
    assert _start(client, study, "p", address="192.0.2.50").status_code == 201
    assert not StartWindow.objects.filter(name="address:gone").exists()
    assert StartWindow.objects.filter(name="address:here").exists()


def test_behind_a_proxy_the_named_header_gives_the_address(client, study, settings):
    settings.EVALSITE_STARTS_PER_ADDRESS = (1, 60)
    settings.EVALSITE_CLIENT_ADDRESS_HEADER = "HTTP_X_FORWARDED_FOR"
    proxy = "10.0.0.1"
    assert _start(client, study, "a", address=proxy, HTTP_X_FORWARDED_FOR="198.51.100.1").status_code == 201
    assert _start(client, study, "b", address=proxy, HTTP_X_FORWARDED_FOR="198.51.100.2, 10.0.0.1").status_code == 201
    assert _start(client, study, "c", address=proxy, HTTP_X_FORWARDED_FOR="198.51.100.1").status_code == 429


def test_addresses_are_stored_only_as_a_keyed_hash(client, study, settings):
    settings.EVALSITE_STARTS_PER_ADDRESS = (10, 60)
    _start(client, study, "p", address="203.0.113.99")
    assert not StartWindow.objects.filter(name__contains="203.0.113").exists()


@pytest.mark.parametrize("value", ["ten", "5/0", "-1/60", "5/x"])
def test_a_bad_limit_in_the_environment_stops_start_up_with_its_name(value):
    env = {"DJANGO_SETTINGS_MODULE": "evalsite.settings", "DJANGO_SECRET_KEY": "k" * 50, "PATH": "/usr/bin:/bin"}
    env["EVALSITE_STARTS_PER_STUDY"] = value
    run = subprocess.run(
        [sys.executable, "-c", "import django; django.setup()"], env=env, capture_output=True, text=True
    )
    assert run.returncode != 0 and "EVALSITE_STARTS_PER_STUDY" in run.stderr and value in run.stderr
