"""Staff-only results pages, exports and figures. Views parse options, call results, answer."""

from __future__ import annotations

import functools
import json
import math

from django.contrib import admin
from django.contrib.auth.views import redirect_to_login
from django.http import HttpResponse, JsonResponse, StreamingHttpResponse
from django.shortcuts import get_object_or_404, redirect, render
from django.views.decorators.cache import never_cache
from django.views.decorators.http import require_safe

from evalsite.analysis import design, figures
from evalsite.analysis.cache import cached_results
from evalsite.analysis.export import responses_csv_chunks, responses_json_chunks
from evalsite.analysis.results import results_csv
from evalsite.analysis.table import Filters
from evalsite.core.errors import BadRequest, Forbidden
from evalsite.stats.inference import CI_METHODS
from evalsite.studies.models import Study
from evalsite.tasks import kind_of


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


def _kind_options(request, study: Study) -> dict:
    """The kind's analysis options from the query string, defaults filled in (400 naming a bad one)."""
    kind = kind_of(study)
    try:
        return kind.option_values({name: request.GET[name] for name in kind.analysis_options if name in request.GET})
    except ValueError as error:
        raise BadRequest(str(error), code="invalid_option") from None


def _result(request, slug: str) -> tuple[Study, dict]:
    study = get_object_or_404(Study, slug=slug)
    filters, method = _options(request)
    return study, cached_results(study, filters, ci_method=method, options=_kind_options(request, study))


@staff_only
def results_page(request, slug: str):
    study, result = _result(request, slug)
    kind = kind_of(study)
    query = request.GET.urlencode()
    return render(
        request,
        "analysis/results.html",
        {
            **admin.site.each_context(request),
            "is_nav_sidebar_enabled": False,
            "study": study,
            "kind": kind,
            "kind_template": kind.results_page_template,
            "result": result,
            "kind_result": result[study.kind],
            "figures": figures.figure_names(result),
            "query": f"?{query}" if query else "",
            "result_json": json.dumps(result, indent=1),
            "include_failed": result["filters"]["failed_attention"] == "included",
            "ci": result["options"]["ci_method"],
            **kind.results_context(result[study.kind]),
        },
    )


@staff_only
def results_json(request, slug: str):
    return JsonResponse(_result(request, slug)[1], json_dumps_params={"indent": 1})


@staff_only
def results_csv_view(request, slug: str):
    study, result = _result(request, slug)
    response = HttpResponse(results_csv(result), content_type="text/csv; charset=utf-8")
    response["Content-Disposition"] = f'attachment; filename="{study.slug}-results.csv"'
    _described_by(request, response, f"/studies/{study.slug}/results.json")
    return response


def _described_by(request, response, json_path: str) -> None:
    """Point a CSV at its JSON twin (same query), which says what made it: the CSV itself holds
    only its header and rows, so that it reads as it is."""
    query = request.META.get("QUERY_STRING", "")
    response["Link"] = f'<{json_path}{"?" + query if query else ""}>; rel="describedby"; type="application/json"'


@staff_only
def responses_export(request, slug: str, fmt: str):
    if fmt not in ("csv", "json"):
        return HttpResponse(status=404)
    study = get_object_or_404(Study, slug=slug)
    filters, _ = _options(request)
    # Streamed: a million responses start arriving at once instead of after the whole file is built.
    if fmt == "json":
        return StreamingHttpResponse(responses_json_chunks(study, filters), content_type="application/json")
    response = StreamingHttpResponse(responses_csv_chunks(study, filters), content_type="text/csv; charset=utf-8")
    response["Content-Disposition"] = f'attachment; filename="{study.slug}-responses.csv"'
    _described_by(request, response, f"/studies/{study.slug}/responses.json")
    return response


@staff_only
def figure(request, slug: str, name: str, fmt: str):
    _, result = _result(request, slug)
    try:
        data = figures.render(result, name, fmt)
    except KeyError:
        return HttpResponse(status=404)
    return HttpResponse(data, content_type="image/png" if fmt == "png" else "image/svg+xml")


def _power(kind, form: dict) -> tuple[dict | None, str]:
    """The kind's power calculation for the form's values; ValueError naming a value that is not
    a finite number (the calculations check the ranges themselves)."""
    values = {}
    for name, text in form.items():
        try:
            values[name] = float(text)
        except ValueError:
            raise ValueError(f"{name}={text!r} is not a number") from None
        if not math.isfinite(values[name]):
            raise ValueError(f"{name}={text!r} must be a finite number")
    return kind.power(values)


@never_cache
def design_page(request, slug: str):
    """Power calculation and dry run for a study (staff only)."""
    if not (request.user.is_authenticated and request.user.is_active and request.user.is_staff):
        return redirect_to_login(request.get_full_path(), login_url="/admin/login/")
    study = get_object_or_404(Study, slug=slug)
    kind = kind_of(study)
    behaviour = json.dumps(kind.default_behaviour)
    raters, dry_run_error = "40", ""
    if request.method == "POST":
        behaviour, raters = request.POST.get("behaviour", ""), request.POST.get("raters", "")
        try:
            spec, n = design.parse_dry_run(study, behaviour, raters)
        except ValueError as error:
            dry_run_error = f"Dry run not started: {error}"
        else:
            copy = design.dry_run(study, spec, n)
            return redirect(f"/studies/{copy.slug}/results/")
    elif request.method != "GET":
        return HttpResponse(status=405)
    form = {field.name: request.GET.get(field.name, field.default) for field in kind.power_inputs}
    power = power_note = power_error = None
    if any(name in request.GET for name in form):
        try:
            power, power_note = _power(kind, form)
        except ValueError as error:
            power_error = str(error)
    n_items = study.items.filter(role="test").count()
    return render(
        request,
        "analysis/design.html",
        {
            **admin.site.each_context(request),
            "is_nav_sidebar_enabled": False,
            "study": study,
            "kind": kind,
            "power_fields": [{"name": f.name, "label": f.label, "value": form[f.name]} for f in kind.power_inputs],
            "power": power,
            "power_note": power_note,
            "power_error": power_error,
            "behaviour": behaviour,
            "raters": raters,
            "dry_run_error": dry_run_error,
            "n_items": n_items,
            "participants_needed": -(-n_items * study.ratings_per_item // max(study.items_per_participant, 1)),
        },
        # A refused value is the asker's to fix: the page again, with its message, as a 400.
        status=400 if (power_error or dry_run_error) else 200,
    )
