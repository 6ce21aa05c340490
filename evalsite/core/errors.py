"""One error hierarchy for the JSON API: each error carries a code, a message and an HTTP status.

Views and services raise these; ``ApiErrorMiddleware`` turns them into
``{"error": CODE, "message": ...}`` with the status, so no view formats an error itself.
"""

from __future__ import annotations


class ApiError(Exception):
    """Base class; subclasses fix ``status`` and a default ``code``."""

    status = 400
    code = "bad_request"

    def __init__(self, message: str, *, code: str | None = None, headers: dict | None = None):
        super().__init__(message)
        self.message = message
        self.headers = headers or {}  # e.g. a 405's Allow
        if code is not None:
            self.code = code

    def as_json(self) -> dict:
        return {"error": self.code, "message": self.message}


class BadRequest(ApiError):
    status = 400
    code = "bad_request"


class NotFound(ApiError):
    status = 404
    code = "not_found"


class Forbidden(ApiError):
    status = 403
    code = "forbidden"


class Conflict(ApiError):
    status = 409
    code = "conflict"


class PayloadTooLarge(ApiError):
    status = 413
    code = "payload_too_large"


class UnsupportedMediaType(ApiError):
    status = 415
    code = "unsupported_media_type"


class ServiceUnavailable(ApiError):
    status = 503
    code = "unavailable"
