"""One schema per endpoint both validates request bodies and is what the OpenAPI document says
(issue 22, "one request schema per endpoint"): the validator agrees with an independent JSON
Schema implementation (jsonschema-rs) on generated bodies, each field's refusal carries its
service's error code, and the served document holds the very schemas the API enforces."""

from __future__ import annotations

import jsonschema_rs
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from evalsite.core.errors import BadRequest
from evalsite.core.schema import validate_body
from evalsite.participation import openapi

BODIES = {"start": openapi.START_BODY, "response": openapi.response_body(), "event": openapi.EVENT_BODY}


def accepted(body, schema) -> bool:
    try:
        validate_body(body, schema)
    except BadRequest:
        return False
    return True


def near_limits(schema: dict):
    """Values on either side of a property's limits, and of every other JSON type."""
    others = st.one_of(
        st.none(), st.booleans(), st.integers(-(2**64), 2**64), st.floats(allow_nan=False, allow_infinity=False),
        st.text(max_size=5), st.lists(st.integers(), max_size=2),
        st.dictionaries(st.text(max_size=3), st.integers(), max_size=2),
    )  # fmt: skip
    options = [others]
    if "enum" in schema:
        options.append(st.sampled_from(schema["enum"]))
    types = schema.get("type")
    types = [types] if isinstance(types, str) else (types or [])
    if "string" in types:
        low, high = schema.get("minLength", 0), schema.get("maxLength", 50)
        options.append(st.integers(max(low - 1, 0), high + 1).map(lambda n: "x" * n))
        if "pattern" in schema:  # blanks, NULs and what JSON Schema's and Python's \s disagree on
            options.append(st.sampled_from(["", " ", "\t\n", "a\x00b", "\x00", "ok", " x ", "\x1c", "\ufeff"]))
    if "integer" in types or "number" in types:
        low, high = schema.get("minimum", -(2**63)), schema.get("maximum", 2**63)
        options.append(st.sampled_from([low - 1, low, low + 1, high - 1, high, high + 1]))
        if "number" in types:
            options.append(st.floats(low - 1, high + 1, allow_nan=False))
    if "object" in types:
        inner = schema.get("additionalProperties", {})
        value = near_limits(inner) if isinstance(inner, dict) else others
        size = schema.get("maxProperties", 3) + 1
        key_length = schema.get("propertyNames", {}).get("maxLength", 4) + 1
        keys = st.one_of(st.text(min_size=1, max_size=4), st.integers(1, key_length).map(lambda n: "k" * n))
        options.append(st.dictionaries(keys, value, max_size=size))
    return st.one_of(options)


def bodies(schema: dict):
    properties = schema["properties"]
    return st.fixed_dictionaries({}, optional={name: near_limits(p) for name, p in properties.items()})


@pytest.mark.parametrize("name", list(BODIES))
@settings(max_examples=400, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@given(data=st.data())
def test_the_validator_agrees_with_jsonschema_rs(name, data):
    schema = BODIES[name]
    body = data.draw(bodies(schema))
    independent = jsonschema_rs.validator_for(schema).is_valid(body)
    assert accepted(body, schema) == independent, body


@pytest.mark.parametrize(
    ("schema", "body", "code"),
    [
        (openapi.START_BODY, {"participant_id": "p"}, "invalid_consent"),
        (openapi.START_BODY, {"participant_id": "", "consent": True}, "invalid_participant"),
        (openapi.START_BODY, {"participant_id": "p" * 201, "consent": True}, "invalid_participant"),
        (openapi.START_BODY, {"participant_id": "p", "consent": 1}, "invalid_consent"),
        (openapi.START_BODY, {"participant_id": "p", "consent": True, "platform": {"a": 1}}, "invalid_platform"),
        (openapi.START_BODY, {"participant_id": "p", "consent": True, "browser_key": ""}, "invalid_browser_key"),
        (openapi.START_BODY, {"participant_id": " \t ", "consent": True}, "invalid_participant"),
        (openapi.START_BODY, {"participant_id": "a\x00", "consent": True}, "invalid_participant"),
        (openapi.START_BODY, {"participant_id": "p", "consent": True, "extra": 1}, "invalid_body"),
        (openapi.START_BODY, {"participant_id": "p", "consent": True, "platform": {"k" * 41: "v"}}, "invalid_platform"),
        (openapi.response_body(), {"item": 2**63, "answer": "1", "response_ms": 5}, "invalid_item"),
        (openapi.response_body(), {"item": True, "answer": "1", "response_ms": 5}, "invalid_item"),
        (openapi.response_body(), {"item": 3, "answer": "1", "response_ms": -1}, "invalid_response_ms"),
        (openapi.response_body(), {"item": 3, "answer": "1", "response_ms": 5, "played": {"a": -1}}, "invalid_played"),
        (openapi.response_body(), {"item": 3, "answer": "x" * 41, "response_ms": 5}, "invalid_answer"),
        (openapi.EVENT_BODY, {"event": "dance"}, "invalid_event"),
        (openapi.EVENT_BODY, {"event": "error", "detail": "d" * 2001}, "invalid_event"),
    ],
)
def test_each_field_is_refused_with_its_services_code(schema, body, code):
    with pytest.raises(BadRequest) as refused:
        validate_body(body, schema)
    assert refused.value.code == code


def test_the_served_document_holds_the_enforced_schemas(client):
    document = client.get("/api/v1/openapi.json").json()
    paths = document["paths"]

    def body_of(path):
        return paths[path]["post"]["requestBody"]["content"]["application/json"]["schema"]

    assert body_of("/api/v1/studies/{slug}/sessions") == openapi.START_BODY
    assert body_of("/api/v1/sessions/{token}/responses") == openapi.response_body()
    assert body_of("/api/v1/sessions/{token}/events") == openapi.EVENT_BODY


@pytest.mark.django_db
def test_the_api_refuses_what_the_schema_refuses_before_the_view(client):
    # No such study: a body the schema refuses is told so first (nothing reaches the database).
    body = {"participant_id": "p" * 500, "consent": True}
    answer = client.post("/api/v1/studies/none/sessions", body, content_type="application/json")
    assert answer.status_code == 400 and answer.json()["error"] == "invalid_participant"


def test_an_integral_float_is_an_integer_as_json_schema_says():
    body = {"item": 7.0, "answer": "1", "response_ms": 1500.0}
    validate_body(body, openapi.response_body())
    assert body == {"item": 7, "answer": "1", "response_ms": 1500}
    assert all(type(body[k]) is int for k in ("item", "response_ms"))
    with pytest.raises(BadRequest):
        validate_body({"item": 7.5, "answer": "1", "response_ms": 5}, openapi.response_body())
