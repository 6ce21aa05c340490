from __future__ import annotations

import logging

from django.db import InterfaceError, OperationalError
from django.http import JsonResponse

from evalsite.core.errors import ApiError, ServiceUnavailable

logger = logging.getLogger(__name__)


class ApiErrorMiddleware:
    """Render any ``ApiError`` escaping a view as its JSON body and status."""

    def __init__(self, get_response):
        self.get_response = get_response

    def __call__(self, request):
        return self.get_response(request)

    def process_exception(self, request, exception):
        if isinstance(exception, ApiError):
            return JsonResponse(exception.as_json(), status=exception.status, headers=exception.headers)
        if isinstance(exception, OperationalError | InterfaceError) and request.path.startswith("/api/"):
            # The database is unreachable (restarting, failing over): the request's transaction
            # was rolled back, unless the failure hit its very commit; either way the client
            # repeats it, and a repeated answer that was stored is refused with 409.
            logger.warning("database unavailable for %s: %s", request.path, str(exception).splitlines()[0])
            error = ServiceUnavailable(
                "the database is unavailable for a moment: try again (an answer that was stored is then refused "
                "with 409 already_answered)"
            )
            response = JsonResponse(error.as_json(), status=error.status)
            response["Retry-After"] = "2"
            return response
        return None


class SecurityHeadersMiddleware:
    """Add the Content Security Policy and Permissions-Policy headers to every response."""

    def __init__(self, get_response):
        from django.conf import settings

        self.get_response = get_response
        self.headers = {
            "Content-Security-Policy": settings.CONTENT_SECURITY_POLICY,
            "Permissions-Policy": settings.PERMISSIONS_POLICY,
        }

    def __call__(self, request):
        response = self.get_response(request)
        for name, value in self.headers.items():
            response.headers.setdefault(name, value)
        return response
