"""The raw-response exports: every counted response once, the columns an analyst reads, the same
in CSV, JSON, the download and the command, and streamed rather than built whole."""

from __future__ import annotations

import csv
import io
import json

import pytest
from django.core.management import call_command
from django.http import StreamingHttpResponse

from evalsite.analysis import export
from evalsite.analysis.export import pseudonym, response_records
from evalsite.analysis.table import Filters
from evalsite.participation.models import Response, Session
from tests.evalsite.factories import take_study

pytestmark = pytest.mark.django_db


@pytest.fixture
def staff(client, django_user_model):
    client.force_login(django_user_model.objects.create_user("analyst", password="a-long-password", is_staff=True))
    return client


@pytest.fixture
def answered(preference_study):
    sessions = [take_study(preference_study, f"p{k}", seed=k) for k in range(4)]
    take_study(preference_study, "half-way", seed=9, answers=2)
    Session.objects.filter(pk=sessions[0].pk).update(status=Session.Status.FAILED_ATTENTION)
    return preference_study


def _reference(study, statuses) -> list[dict]:
    """The rows built from model instances, following the assignment (not the response's copies)."""
    rows = []
    for r in Response.objects.filter(
        assignment__session__study=study, assignment__session__status__in=statuses
    ).order_by("id"):
        a = r.assignment
        left, right = (a.item.second, a.item.first) if a.swapped else (a.item.first, a.item.second)
        rows.append(
            {
                "response": r.pk, "participant": pseudonym(a.session.participant_id),
                "session_status": a.session.status, "item": a.item_id, "item_role": a.item.role,
                "first_system": a.item.first.system.slug, "second_system": a.item.second.system.slug,
                "left_system": left.system.slug, "right_system": right.system.slug,
                "sentence": a.item.sentence.key if a.item.sentence else "", "emotion": a.item.emotion,
                "condition": a.item.condition, "position": a.position, "answer": r.answer,
                "canonical": r.canonical, "correct": "" if r.correct is None else r.correct,
                "response_ms": r.response_ms, "played": json.dumps(r.played, sort_keys=True),
                "served": a.served.isoformat(), "answered": r.created.isoformat(),
            }
        )  # fmt: skip
    return rows


def _csv_records(text: str) -> list[dict]:
    """The rows, read as they are (no comment lines to skip), and the same through pandas."""
    import pandas

    assert not text.startswith("#")
    records = list(csv.DictReader(io.StringIO(text)))
    frame = pandas.read_csv(io.StringIO(text), dtype=str, keep_default_na=False)
    assert list(frame.columns) == next(csv.reader(io.StringIO(text))) and len(frame) == len(records)
    return records


def _stringly(rows: list[dict]) -> list[dict]:
    return [{key: str(value) for key, value in row.items()} for row in rows]


@pytest.mark.parametrize("failed", [False, True])
def test_the_records_match_the_responses_read_through_their_assignments(answered, failed):
    filters = Filters(include_failed_attention=failed)
    records = list(response_records(answered, filters))
    assert records == _reference(answered, filters.statuses())
    roles = {r["item_role"] for r in records}
    assert {"test", "practice"} <= roles and any(r["left_system"] == r["second_system"] for r in records)
    assert len({r["session_status"] for r in records}) == 1 + failed  # active/completed ... and failed


def test_the_download_is_streamed_and_csv_and_json_hold_the_same_rows(staff, answered):
    for fmt in ("csv", "json"):
        response = staff.get(f"/studies/{answered.slug}/responses.{fmt}")
        assert response.status_code == 200 and isinstance(response, StreamingHttpResponse)
    text = b"".join(staff.get(f"/studies/{answered.slug}/responses.csv").streaming_content).decode()
    data = json.loads(b"".join(staff.get(f"/studies/{answered.slug}/responses.json").streaming_content))
    assert text.splitlines()[0] == ",".join(export.response_columns(answered))  # the header, first
    assert data["filters"]["failed_attention"] == "excluded"
    assert _csv_records(text) == _stringly(data["responses"]) == _stringly(_reference(answered, Filters().statuses()))


def test_pieces_of_a_few_rows_join_to_the_whole(answered, monkeypatch, tmp_path):
    whole_csv = "".join(export.responses_csv_chunks(answered, Filters()))
    whole_json = json.loads("".join(export.responses_json_chunks(answered, Filters(), indent=1)))
    monkeypatch.setattr(export, "_CHUNK", 3)
    pieces = list(export.responses_csv_chunks(answered, Filters()))
    assert len(pieces) > 4 and "".join(pieces) == whole_csv
    assert json.loads("".join(export.responses_json_chunks(answered, Filters()))) == whole_json
    call_command("export_results", answered.slug, "--format", "csv", "--responses", "-o", str(tmp_path / "r.csv"))
    assert (tmp_path / "r.csv").read_text() == whole_csv


def test_a_study_without_responses_exports_its_header_and_no_rows(preference_study):
    text = "".join(export.responses_csv_chunks(preference_study, Filters()))
    assert text.splitlines() == [",".join(export.response_columns(preference_study))] and _csv_records(text) == []
    assert "main_system" not in text and "left_system" in text  # the kind's own item columns
    data = json.loads("".join(export.responses_json_chunks(preference_study, Filters())))
    assert data["responses"] == [] and data["study"] == preference_study.slug
