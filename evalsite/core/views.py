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
