"""The participant JSON API (docs/participant-api.md). Views parse, call a service, answer.

Sessions are identified by their unguessable token in the URL, not by cookies, so the API is
exempt from CSRF (there is no ambient credential for another site to ride on).
"""

from __future__ import annotations

import functools

from django.http import JsonResponse
from django.utils import timezone
from django.views.decorators.cache import never_cache
from django.views.decorators.csrf import csrf_exempt

from evalsite.core import jsonbody, schema
from evalsite.core.errors import ApiError, NotFound, PayloadTooLarge, UnsupportedMediaType
from evalsite.participation import openapi as openapi_doc
from evalsite.participation import ratelimit, resume, selectors, services
from evalsite.participation.openapi import openapi_document
from evalsite.studies.models import Study

MAX_BODY_BYTES = 16 * 1024


class MethodNotAllowed(ApiError):
    status = 405
    code = "method_not_allowed"


def api_view(*methods: str, body_schema=None):
    """JSON in, JSON out; refuse other methods, oversize and malformed bodies, and bodies that
    ``body_schema`` (the schema the OpenAPI document publishes, or a function returning it)
    refuses, with an ApiError."""

    def decorate(view):
        @functools.wraps(view)
        @csrf_exempt
        @never_cache
        def wrapper(request, *args, **kwargs):
            if request.method not in methods:
                raise MethodNotAllowed(
                    f"{request.method} is not allowed here; use {' or '.join(methods)}",
                    headers={"Allow": ", ".join(methods)},
                )
            body = None
            if request.method == "POST":
                _require_json(request)
                length = int(request.META.get("CONTENT_LENGTH") or 0)
                if length > MAX_BODY_BYTES:
                    raise PayloadTooLarge(f"the body has {length} bytes; the limit is {MAX_BODY_BYTES}")
                raw = request.read(MAX_BODY_BYTES + 1)
                if len(raw) > MAX_BODY_BYTES:
                    raise PayloadTooLarge(f"the body is over the limit of {MAX_BODY_BYTES} bytes")
                body = jsonbody.parse(raw)
                if body_schema is not None:
                    schema.validate_body(body, body_schema() if callable(body_schema) else body_schema)
            return view(request, body, *args, **kwargs)

        return wrapper

    return decorate


def _require_json(request) -> None:
    """POST bodies must say they are JSON. A text/plain POST is a cross-origin "simple request"
    that a browser sends from any site without asking first; application/json needs a preflight,
    which this site never grants. An empty body (``complete`` needs none) may have any type:
    there is nothing to read, and WSGI servers label a missing type text/plain."""
    media = request.content_type or ""
    if media != "application/json" and int(request.META.get("CONTENT_LENGTH") or 0):
        message = f"the body is {media or 'untyped'}; send it as application/json"
        raise UnsupportedMediaType(message, headers={"Accept-Post": "application/json"})


def _session(token: str):
    session = selectors.session_by_token(token)
    if session is None:
        raise NotFound("no such session", code="unknown_session")
    return session


def _study(slug: str) -> Study:
    study = selectors.study_by_slug(slug)
    if study is None:
        raise NotFound(f"no study {slug!r}", code="unknown_study")
    return study


@api_view("POST", body_schema=openapi_doc.START_BODY)
def sessions_create(request, body, slug):
    study = _study(slug)
    ratelimit.check_start(request, study.pk, timezone.now())
    start = services.session_start(
        study=study,
        participant_id=body.get("participant_id"),
        consent=body.get("consent"),
        platform=body.get("platform"),
        user_agent=request.META.get("HTTP_USER_AGENT", ""),
        browser_key=body.get("browser_key"),
        resume_code=body.get("resume_code"),
        staff=request.user.is_staff,
    )
    session = start.session
    payload = {"session": session.token, "items_total": selectors.progress(session)["total"], "resumed": start.resumed}
    if session.is_active:
        payload["resume_code"] = resume.resume_code(session.token)
    else:
        completion = services.completion_for(session)
        payload.update(completion_code=completion.code, redirect_url=completion.redirect_url, outcome=completion.status)
    return JsonResponse(payload, status=200 if start.resumed else 201)


@api_view("GET")
def session_next(request, body, token):
    session = _session(token)
    current, upcoming = services.current_and_upcoming(session) if session.is_active else (None, [])
    return JsonResponse(selectors.shown_payload(session, current, upcoming, selectors.progress(session)))


@api_view("POST", body_schema=openapi_doc.response_body)
def session_responses(request, body, token):
    session = _session(token)
    recorded = services.response_record(
        session=session,
        item=body.get("item"),
        answer=body.get("answer"),
        response_ms=body.get("response_ms"),
        played=body.get("played", {}),
    )
    response = recorded.response
    return JsonResponse(
        {
            "item": response.assignment.item_id,
            "answer": response.answer,
            "progress": recorded.progress,
            "next": selectors.shown_payload(session, recorded.current, recorded.upcoming, recorded.progress),
        },
        status=201,
    )


@api_view("POST")
def session_complete(request, body, token):
    completion = services.session_complete(session=_session(token))
    return JsonResponse(
        {"completion_code": completion.code, "redirect_url": completion.redirect_url, "outcome": completion.status}
    )


@api_view("POST", body_schema=openapi_doc.EVENT_BODY)
def session_events(request, body, token):
    services.playback_event_record(
        session=_session(token),
        item=body.get("item"),
        slot=body.get("slot", ""),
        event=body.get("event"),
        detail=body.get("detail", ""),
    )
    return JsonResponse({"recorded": True}, status=201)


@api_view("GET")
def openapi(request, body):
    return JsonResponse(openapi_document())
