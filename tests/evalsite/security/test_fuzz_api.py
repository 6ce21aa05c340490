"""Fuzz the participant API from its own OpenAPI document (schemathesis): never a 500, and every
refusal is a JSON error with a code and a message."""

from __future__ import annotations

import os

import pytest
import schemathesis
from django.core.wsgi import get_wsgi_application
from hypothesis import HealthCheck, settings
from schemathesis.config import SchemathesisConfig

from evalsite.participation import services
from tests.evalsite.factories import bare_stimuli, create_study

# A body too large to read is refused (413) before its schema is looked at, and one not sent as
# JSON (415): both are rejections of schema-violating data, as 400 is.
CONFIG = SchemathesisConfig.from_str(
    """
[checks.negative_data_rejection]
expected-statuses = [400, 401, 403, 404, 406, 413, 415, 422]
"""
)
schema = schemathesis.openapi.from_wsgi("/api/v1/openapi.json", get_wsgi_application(), config=CONFIG)


@pytest.fixture(autouse=True)
def keep_the_test_connection():
    """The WSGI handler closes a connection after a request that raised a database error (as it
    should in production); inside a test transaction that would end the test's connection, so the
    signal is held off here as Django's own test client does."""
    from django.core.signals import request_finished, request_started
    from django.db import close_old_connections

    request_started.disconnect(close_old_connections)
    request_finished.disconnect(close_old_connections)
    yield
    request_started.connect(close_old_connections)
    request_finished.connect(close_old_connections)


@pytest.fixture
def live_session(db):
    """A real study and session, so that generated requests also reach the deeper checks."""
    bare_stimuli(systems=["base", "full"], sentences=["a", "b"], emotions=["happy"])
    study = create_study(
        slug="fuzz", kind="preference", systems=["base", "full"], sentences=["a", "b"], emotions=["happy"]
    )
    return services.session_start(study=study, participant_id="fuzzer", consent=True).session


@pytest.mark.slow
@schema.parametrize()
@settings(max_examples=60, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@pytest.mark.django_db
def test_participant_api_never_fails_with_a_server_error(case, live_session):
    # Half the generated paths use the real study and session (the rest exercise the 404s).
    if "token" in (case.path_parameters or {}) and hash(str(case.body)) % 2 == 0:
        case.path_parameters["token"] = live_session.token
    if "slug" in (case.path_parameters or {}) and hash(str(case.body)) % 2 == 0:
        case.path_parameters["slug"] = "fuzz"
    response = case.call()
    assert response.status_code < 500, (case.path, case.body, response.text[:300])
    if 400 <= response.status_code < 500:
        body = response.json()
        assert set(body) == {"error", "message"} and body["error"] and body["message"]


# Every schemathesis check (status codes and content types the document declares, response
# bodies against their schemas, schema-invalid data refused, schema-valid data taken or refused
# only as a conflict with the session's state, Allow headers, ...), on VTTS_FUZZ_EXAMPLES cases
# per operation (default 100; docs/reliability.md records a run of 1,000 per operation, 5,000
# cases over the five).
EXAMPLES = int(os.environ.get("VTTS_FUZZ_EXAMPLES", "100"))


@pytest.mark.slow
@schema.parametrize()
@settings(max_examples=EXAMPLES, deadline=None, suppress_health_check=list(HealthCheck), derandomize=True)
@pytest.mark.django_db
def test_every_schemathesis_check_holds(case, live_session):
    if "token" in (case.path_parameters or {}) and hash(str(case.body)) % 2 == 0:
        case.path_parameters["token"] = live_session.token
    if "slug" in (case.path_parameters or {}) and hash(str(case.body)) % 2 == 0:
        case.path_parameters["slug"] = "fuzz"
    case.call_and_validate()
