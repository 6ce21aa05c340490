"""Staff-only results pages, exports and figures. Views parse options, call results, answer."""

from __future__ import annotations

import functools
import json

from django.contrib.auth.views import redirect_to_login
from django.http import HttpResponse, JsonResponse
from django.shortcuts import get_object_or_404, render
from django.views.decorators.cache import never_cache
from django.views.decorators.http import require_safe

from evalsite.analysis import figures
from evalsite.analysis.results import responses_csv, responses_json, results_build, results_csv
from evalsite.analysis.stats import CI_METHODS
from evalsite.analysis.table import Filters
from evalsite.core.errors import BadRequest, Forbidden
from evalsite.studies.models import Study


def staff_only(view):
    """Staff see results; anyone else is sent to the login page (or gets a JSON 403 for data)."""

    @functools.wraps(view)
    @never_cache
    @require_safe
    def wrapper(request, *args, **kwargs):
        if not (request.user.is_authenticated and request.user.is_active and request.user.is_staff):
            if request.path.endswith((".json", ".csv", ".png", ".svg")):
                raise Forbidden("results are for staff: sign in at /admin/ first", code="staff_only")
            return redirect_to_login(request.get_full_path(), login_url="/admin/login/")
        return view(request, *args, **kwargs)

    return wrapper


def _options(request) -> tuple[Filters, str]:
    include = request.GET.get("include_failed_attention", "0")
    if include not in ("0", "1"):
        raise BadRequest(f"include_failed_attention={include!r} must be 0 or 1", code="invalid_filter")
    method = request.GET.get("ci", "wilson")
    if method not in CI_METHODS:
        raise BadRequest(f"ci={method!r} must be one of {', '.join(CI_METHODS)}", code="invalid_ci")
    return Filters(include_failed_attention=include == "1"), method


def _result(request, slug: str) -> tuple[Study, dict]:
    study = get_object_or_404(Study, slug=slug)
    filters, method = _options(request)
    return study, results_build(study, filters, ci_method=method)


@staff_only
def results_page(request, slug: str):
    study, result = _result(request, slug)
    query = request.GET.urlencode()
    return render(
        request,
        "analysis/results.html",
        {
            "study": study,
            "result": result,
            "kind_result": result[study.kind],
            "figures": figures.figure_names(result),
            "query": f"?{query}" if query else "",
            "result_json": json.dumps(result, indent=1),
            "include_failed": result["filters"]["failed_attention"] == "included",
            "ci": result["options"]["ci_method"],
            "confusion": _confusion_rows(result) if study.kind == "emotion" else [],
        },
    )


def _confusion_rows(result: dict) -> list[dict]:
    """The confusion matrices laid out for the template: a row per true emotion."""
    out = []
    for name, c in result["emotion"]["conditions"].items():
        rows = [
            {
                "label": truth,
                "cells": [
                    {
                        "count": c["counts"][i][j],
                        "rate": c["rates"][i][j],
                        "low": c["ci_low"][i][j],
                        "high": c["ci_high"][i][j],
                        "diagonal": i == j,
                    }
                    for j in range(len(c["labels"]))
                ],
                "per_emotion": c["per_emotion"][truth],
            }
            for i, truth in enumerate(c["labels"])
        ]
        out.append({"condition": name, "labels": c["labels"], "rows": rows, "summary": c})
    return out


@staff_only
def results_json(request, slug: str):
    return JsonResponse(_result(request, slug)[1], json_dumps_params={"indent": 1})


@staff_only
def results_csv_view(request, slug: str):
    study, result = _result(request, slug)
    response = HttpResponse(results_csv(result), content_type="text/csv; charset=utf-8")
    response["Content-Disposition"] = f'attachment; filename="{study.slug}-results.csv"'
    return response


@staff_only
def responses_export(request, slug: str, fmt: str):
    if fmt not in ("csv", "json"):
        return HttpResponse(status=404)
    study = get_object_or_404(Study, slug=slug)
    filters, _ = _options(request)
    if fmt == "json":
        return JsonResponse(responses_json(study, filters))
    response = HttpResponse(responses_csv(study, filters), content_type="text/csv; charset=utf-8")
    response["Content-Disposition"] = f'attachment; filename="{study.slug}-responses.csv"'
    return response


@staff_only
def figure(request, slug: str, name: str, fmt: str):
    _, result = _result(request, slug)
    try:
        data = figures.render(result, name, fmt)
    except KeyError:
        return HttpResponse(status=404)
    return HttpResponse(data, content_type="image/png" if fmt == "png" else "image/svg+xml")
