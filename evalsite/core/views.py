from __future__ import annotations

from django.db import DatabaseError, connection
from django.http import JsonResponse
from django.views.decorators.cache import never_cache
from django.views.decorators.http import require_safe


@never_cache
@require_safe
def healthz(request):
    """Report whether the site can reach its database: 200 when it can, 503 when not."""
    database = {"vendor": connection.vendor}
    try:
        with connection.cursor() as cursor:
            cursor.execute("SELECT 1")
            cursor.fetchone()
        database["status"] = "ok"
    except DatabaseError as error:
        database.update(status="error", message=str(error).splitlines()[0] if str(error) else "unreachable")
    healthy = database["status"] == "ok"
    return JsonResponse(
        {"status": "ok" if healthy else "degraded", "database": database}, status=200 if healthy else 503
    )


def _is_api(request) -> bool:
    return request.path.startswith("/api/")


def not_found(request, exception=None):
    """404: JSON under /api/ (no HTML page for a client that parses JSON), Django's page elsewhere."""
    if _is_api(request):
        return JsonResponse({"error": "not_found", "message": f"no such resource: {request.path}"}, status=404)
    from django.views.defaults import page_not_found

    return page_not_found(request, exception)


def server_error(request):
    """500: JSON under /api/, Django's page elsewhere (the error is logged either way)."""
    if _is_api(request):
        return JsonResponse({"error": "server_error", "message": "the server failed; please try again"}, status=500)
    from django.views.defaults import server_error as default

    return default(request)
