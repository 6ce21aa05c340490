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
