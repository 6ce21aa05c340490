"""The OpenAPI 3.1 document of the participant API, served at /api/v1/openapi.json."""

from __future__ import annotations

from evalsite.tasks import KINDS

ERROR = {
    "type": "object",
    "required": ["error", "message"],
    "properties": {"error": {"type": "string"}, "message": {"type": "string"}},
}
PROGRESS = {
    "type": "object",
    "required": ["done", "total"],
    "properties": {"done": {"type": "integer", "minimum": 0}, "total": {"type": "integer", "minimum": 0}},
}


def _stimulus() -> dict:
    return {
        "type": "object",
        "required": ["slot", "url", "media", "duration"],
        "properties": {
            "slot": {"enum": list(dict.fromkeys(slot for kind in KINDS.values() for slot in kind.slots))},
            "url": {"type": "string"},
            "media": {"enum": ["video", "audio"]},
            "duration": {"type": "number"},
        },
    }


def _item() -> dict:
    return {
        "type": "object",
        "required": ["id", "task", "stimuli", "choices"],
        "properties": {
            "id": {"type": "integer"},
            "task": {"enum": list(KINDS)},
            "practice": {"type": "boolean"},
            "feedback": {"type": "string", "description": "the practice item only: shown once it is answered"},
            "prompt": {"type": "string"},
            "stimuli": {"type": "array", "items": _stimulus()},
            "choices": {
                "type": "array",
                "items": {
                    "type": "object",
                    "properties": {"value": {"type": "string"}, "label": {"type": "string"}, "key": {"type": "string"}},
                },
            },
            "allow_replay": {"type": "boolean"},
        },
    }


def _shown() -> dict:
    return {
        "type": "object",
        "required": ["item", "complete", "progress"],
        "properties": {
            "item": {"oneOf": [_item(), {"type": "null"}]},
            "complete": {"type": "boolean"},
            "progress": PROGRESS,
            "preload": {
                "type": "array",
                "items": {
                    "type": "object",
                    "required": ["url", "media"],
                    "properties": {"url": {"type": "string"}, "media": {"enum": ["video", "audio"]}},
                },
            },
        },
    }


TOKEN = {"name": "token", "in": "path", "required": True, "schema": {"type": "string"}}

# The request bodies: published in the document and enforced by the API (evalsite/core/schema.py)
# before a view runs. ``x-error`` is the error code of a field's refusal, the services' own.
# Every body these schemas allow fits in the 16 KiB a body may have, even with every character
# escaped (6 bytes each), so that no valid body is refused for its size.
ITEM_ID = {"type": "integer", "minimum": 1, "maximum": 2**63 - 1, "x-error": "invalid_item"}
SHORT_TEXT = 200
# No NUL (PostgreSQL text cannot hold it); an id has one character that is not a blank.
NO_NUL = {"pattern": "^[^\\u0000]*$", "x-pattern-says": "no NUL characters"}
ID_TEXT = {
    "pattern": "^[^\\u0000]*[^\\u0000\\t\\n\\r ][^\\u0000]*$",
    "x-pattern-says": "something other than blanks, and no NUL characters",
}

# Unknown fields are refused: the bodies are small and the page sends exactly these.
START_BODY = {
    "type": "object",
    "additionalProperties": False,
    "required": ["participant_id", "consent"],
    "properties": {
        "participant_id": {
            "type": "string", "minLength": 1, "maxLength": SHORT_TEXT, **ID_TEXT, "x-error": "invalid_participant",
        },
        "platform": {
            "type": "object",
            "maxProperties": 10,
            "propertyNames": {"type": "string", "maxLength": 40, **NO_NUL},
            "additionalProperties": {"type": "string", "maxLength": 100, **NO_NUL},
            "x-error": "invalid_platform",
        },
        "consent": {"type": "boolean", "x-error": "invalid_consent"},
        "browser_key": {"type": "string", "minLength": 1, "maxLength": SHORT_TEXT, "x-error": "invalid_browser_key"},
        "resume_code": {"type": "string", "minLength": 1, "maxLength": SHORT_TEXT, "x-error": "invalid_resume_code"},
    },
}  # fmt: skip


def response_body() -> dict:
    """The answer's schema: ``answer`` is one of the registered kinds' choices (which of them the
    item shown takes is a rule of the session's state: 409 ``invalid_answer`` otherwise)."""
    answers = sorted({choice for kind in KINDS.values() for choice in kind.choice_values()})
    return {
        "type": "object",
        "additionalProperties": False,
        "required": ["item", "answer", "response_ms"],
        "properties": {
            "item": ITEM_ID,
            "answer": {"enum": answers, "x-error": "invalid_answer"},
            "response_ms": {"type": "integer", "minimum": 0, "maximum": 86_400_000, "x-error": "invalid_response_ms"},
            "played": {
                "type": "object",
                "maxProperties": 10,
                "propertyNames": {"type": "string", "maxLength": 20},
                "additionalProperties": {"type": "number", "minimum": 0, "maximum": 86_400},
                "x-error": "invalid_played",
            },
        },
    }


EVENT_BODY = {
    "type": "object",
    "additionalProperties": False,
    "required": ["event"],
    "properties": {
        "item": {**ITEM_ID, "type": ["integer", "null"]},
        "slot": {"type": "string", "maxLength": 10, **NO_NUL, "x-error": "invalid_event"},
        "event": {"enum": ["error", "stalled", "play", "ended"], "x-error": "invalid_event"},
        "detail": {"type": "string", "maxLength": 2000, **NO_NUL, "x-error": "invalid_event"},
    },
}


def _json(schema: dict, description: str) -> dict:
    return {"description": description, "content": {"application/json": {"schema": schema}}}


def _errors(*statuses: int) -> dict:
    text = {
        400: "malformed body or invalid value",
        404: "unknown study or session",
        405: "method not allowed",
        409: "conflict with the session's state",
        413: "body too large",
        415: "body not sent as application/json",
        429: "too many session starts from this address or for this study (Retry-After)",
    }
    return {str(s): _json({"$ref": "#/components/schemas/Error"}, text[s]) for s in statuses}


def _body(schema: dict) -> dict:
    return {"required": True, "content": {"application/json": {"schema": schema}}}


def openapi_document() -> dict:
    return {
        "openapi": "3.1.0",
        "info": {
            "title": "Expressive VTTS participant API",
            "version": "1",
            "description": "What the participant pages use; see docs/participant-api.md.",
        },
        "paths": {
            "/api/v1/studies/{slug}/sessions": {
                "post": {
                    "summary": "Start (or resume) a participant's session",
                    "parameters": [{"name": "slug", "in": "path", "required": True, "schema": {"type": "string"}}],
                    "requestBody": _body(START_BODY),
                    "responses": {
                        "201": _json(
                            {
                                "type": "object",
                                "required": ["session", "items_total"],
                                "properties": {
                                    "session": {"type": "string"},
                                    "items_total": {"type": "integer"},
                                    "resumed": {"type": "boolean"},
                                    "resume_code": {"type": "string"},
                                    "completion_code": {"type": "string"},
                                    "redirect_url": {"type": "string"},
                                    "outcome": {"enum": ["completed", "failed_attention", "expired", "no_consent"]},
                                },
                            },
                            "session started (without consent: finished at once, with the no-consent code)",
                        ),
                        "200": {
                            "description": "an unfinished session resumed, or a finished one's code given again "
                            "to its participant (same body)"
                        },
                        **_errors(400, 404, 405, 409, 413, 415, 429),
                    },
                }
            },
            "/api/v1/sessions/{token}/next": {
                "get": {
                    "summary": "The item to show now",
                    "parameters": [TOKEN],
                    "responses": {
                        "200": _json(_shown(), "the current item, or null when all are answered"),
                        **_errors(404, 405, 409),
                    },
                }
            },
            "/api/v1/sessions/{token}/responses": {
                "post": {
                    "summary": "Answer the current item",
                    "parameters": [TOKEN],
                    "requestBody": _body(response_body()),
                    "responses": {
                        "201": _json(
                            {
                                "type": "object",
                                "required": ["item", "answer", "progress", "next"],
                                "properties": {
                                    "item": {"type": "integer"},
                                    "answer": {"type": "string"},
                                    "progress": PROGRESS,
                                    "next": _shown(),
                                },
                            },
                            "recorded; next is what GET next would now answer (the next item, served)",
                        ),
                        **_errors(400, 404, 405, 409, 413, 415),
                    },
                }
            },
            "/api/v1/sessions/{token}/complete": {
                "post": {
                    "summary": "Finish; returns the completion code and where to go",
                    "parameters": [TOKEN],
                    "responses": {
                        "200": _json(
                            {
                                "type": "object",
                                "required": ["completion_code", "redirect_url", "outcome"],
                                "properties": {
                                    "completion_code": {"type": "string"},
                                    "redirect_url": {"type": "string"},
                                    "outcome": {"enum": ["completed", "failed_attention", "expired"]},
                                },
                            },
                            "the code (the same again on a repeated call)",
                        ),
                        **_errors(404, 405, 409, 413, 415),
                    },
                }
            },
            "/api/v1/sessions/{token}/events": {
                "post": {
                    "summary": "Log a playback event (failures with the browser's error)",
                    "parameters": [TOKEN],
                    "requestBody": _body(EVENT_BODY),
                    "responses": {"201": _json({"type": "object"}, "logged"), **_errors(400, 404, 405, 413, 415)},
                }
            },
        },
        "components": {"schemas": {"Error": ERROR}},
    }
