from __future__ import annotations

from django.http import JsonResponse

from evalsite.core.errors import ApiError


class ApiErrorMiddleware:
    """Render any ``ApiError`` escaping a view as its JSON body and status."""

    def __init__(self, get_response):
        self.get_response = get_response

    def __call__(self, request):
        return self.get_response(request)

    def process_exception(self, request, exception):
        if isinstance(exception, ApiError):
            return JsonResponse(exception.as_json(), status=exception.status)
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
