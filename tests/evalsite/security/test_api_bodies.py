"""Issue 22, item 5: bodies that Python's json takes but no JSON peer sends are 4xx, never 500,
and record nothing; a 405 says what is allowed; only application/json bodies are read."""

from __future__ import annotations

import json

import pytest

from evalsite.core import jsonbody
from evalsite.core.errors import BadRequest
from evalsite.participation.models import PlaybackEvent, Response, Session
from tests.evalsite.factories import add_stimuli, create_study

pytestmark = pytest.mark.django_db


@pytest.fixture
def study(clip_library, media_root):
    add_stimuli(clip_library, systems=["full"], sentences=["s1"], emotions=["neutral"])
    return create_study(kind="realism", systems=["full"], sentences=["s1"], emotions=["neutral"])


@pytest.fixture
def token(client, study):
    body = {"participant_id": "p", "consent": True, "browser_key": "k"}
    return client.post(f"/api/v1/studies/{study.slug}/sessions", body, content_type="application/json").json()[
        "session"
    ]


def _raw(client, url, text, content_type="application/json"):
    return client.generic("POST", url, text.encode("utf-8", "surrogatepass"), content_type=content_type)


def _recorded() -> tuple[int, int, int]:
    return Session.objects.count(), Response.objects.count(), PlaybackEvent.objects.count()


SESSION_BODIES = {
    "lone surrogate in participant_id": '{"participant_id": "\\ud800", "consent": true}',
    "nested 1000 deep": "[" * 1000 + "]" * 1000,
    "platform nested 1000 deep": '{"participant_id": "x", "consent": true, "platform": '
    + '{"a": ' * 1000
    + "1"
    + "}" * 1000
    + "}",
    "NaN": '{"participant_id": "x", "consent": NaN}',
}
ANSWER_BODIES = {
    "item id 2**63": '{"item": 9223372036854775808, "answer": "3", "response_ms": 1, "played": {}}',
    "played Infinity": '{"item": 1, "answer": "3", "response_ms": 1, "played": {"main": Infinity}}',
    "played 1e400": '{"item": 1, "answer": "3", "response_ms": 1, "played": {"main": 1e400}}',
    "-Infinity response_ms": '{"item": 1, "answer": "3", "response_ms": -Infinity, "played": {}}',
}


@pytest.mark.parametrize("name", SESSION_BODIES)
def test_malformed_session_starts_are_400(client, study, name):
    before = _recorded()
    answer = _raw(client, f"/api/v1/studies/{study.slug}/sessions", SESSION_BODIES[name])
    assert answer.status_code == 400 and answer.json()["error"] == "malformed_json", answer.content
    assert _recorded() == before


@pytest.mark.parametrize("name", ANSWER_BODIES)
def test_malformed_answers_are_400(client, token, name):
    before = _recorded()
    answer = _raw(client, f"/api/v1/sessions/{token}/responses", ANSWER_BODIES[name])
    assert answer.status_code == 400 and answer.json()["error"] == "malformed_json", answer.content
    assert _recorded() == before


def test_a_lone_surrogate_in_an_event_detail_is_400(client, token):
    body = '{"item": null, "slot": "main", "event": "error", "detail": "\\udfff broken"}'
    answer = _raw(client, f"/api/v1/sessions/{token}/events", body)
    assert answer.status_code == 400 and answer.json()["error"] == "malformed_json"
    assert not PlaybackEvent.objects.exists()


@pytest.mark.parametrize("content_type", ["text/plain", "application/x-www-form-urlencoded", "multipart/form-data"])
def test_bodies_not_sent_as_json_are_415_and_read_not_at_all(client, study, content_type):
    # text/plain is what a page on another site can POST without a preflight.
    body = json.dumps({"participant_id": "cross-site", "consent": True})
    answer = _raw(client, f"/api/v1/studies/{study.slug}/sessions", body, content_type=content_type)
    assert answer.status_code == 415 and answer.json()["error"] == "unsupported_media_type"
    assert answer["Accept-Post"] == "application/json"
    assert not Session.objects.exists()


@pytest.mark.parametrize("content_type", ["", "text/plain"])  # WSGI servers label a missing type text/plain
def test_completing_with_no_body_is_fine_whatever_its_type(client, token, content_type):
    answer = client.generic("POST", f"/api/v1/sessions/{token}/complete", b"", content_type=content_type)
    assert answer.status_code == 409 and answer.json()["error"] == "not_finished"  # read, not refused


@pytest.mark.parametrize(("method", "path", "allowed"), [
    ("TRACE", "/api/v1/studies/{slug}/sessions", "POST"),
    ("PUT", "/api/v1/sessions/{token}/next", "GET"),
    ("DELETE", "/api/v1/sessions/{token}/responses", "POST"),
])  # fmt: skip
def test_a_405_names_the_allowed_methods(client, study, token, method, path, allowed):
    answer = client.generic(method, path.format(slug=study.slug, token=token))
    assert answer.status_code == 405 and answer["Allow"] == allowed
    assert answer.json()["error"] == "method_not_allowed"


# ---- the parser itself


def _depth(value) -> int:
    """Nesting depth of a parsed value, by recursion: the independent count."""
    if isinstance(value, dict):
        return 1 + max((_depth(v) for v in value.values()), default=0)
    if isinstance(value, list):
        return 1 + max((_depth(v) for v in value), default=0)
    return 0


@pytest.mark.parametrize("text", [
    '{"a": [1, {"b": "]]]]]]]]]]"}], "c": "\\"[[[[[[[[[["}',
    '{"a": {"b": {"c": {"d": {"e": {"f": {"g": {}}}}}}}}',
    '{"s": "\\\\", "t": [[], [[]], {"u": [{}]}]}',
    "{}",
])  # fmt: skip
def test_the_bracket_depth_counts_only_brackets_outside_strings(text):
    assert jsonbody._bracket_depth(text) == _depth(json.loads(text))


def test_the_depth_limit_and_the_64_bit_range_are_exact():
    nested = '{"a": ' * (jsonbody.MAX_DEPTH - 1) + "{}" + "}" * (jsonbody.MAX_DEPTH - 1)
    assert _depth(jsonbody.parse(nested.encode())) == jsonbody.MAX_DEPTH
    with pytest.raises(BadRequest, match="deeper"):
        jsonbody.parse(('{"a": ' + nested + "}").encode())
    assert jsonbody.parse(b'{"n": 9223372036854775807, "m": -9223372036854775808}')["n"] == 2**63 - 1
    for bad in (b'{"n": 9223372036854775808}', b'{"n": -9223372036854775809}', b'{"n": [1, 2, 1e999]}'):
        with pytest.raises(BadRequest):
            jsonbody.parse(bad)
