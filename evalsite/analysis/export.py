"""A study's raw responses, one tidy row each, streamed as CSV or JSON.

A million responses as model instances (four joined models each) took tens of seconds and all of
them in memory before the first byte left. The rows here come from one values query over the
responses, with each item's and each session's columns worked out once, and are written as they
are read: a download starts at once and the site holds one chunk at a time.
"""

from __future__ import annotations

import csv
import io
import json
from collections.abc import Iterator

from evalsite.analysis.table import Filters
from evalsite.core.keyed import site_digest
from evalsite.participation.models import Response, Session
from evalsite.studies.models import Item, Study
from evalsite.tasks import kind_of

_CHUNK = 5_000  # rows per database fetch and per streamed piece

# What the values query reads of each response (study, session and item are its own copies).
_RESPONSE_COLUMNS = (
    "id", "session_id", "item_id", "swapped", "assignment__position", "assignment__served",
    "answer", "canonical", "correct", "response_ms", "played", "created",
)  # fmt: skip


def pseudonym(participant_id: str) -> str:
    """A stable pseudonym: the platform's ID never leaves the site in an export."""
    return f"P-{site_digest(participant_id).hex()[:12]}"


def response_records(study: Study, filters: Filters, *, all_items: bool = True) -> Iterator[dict]:
    """One dict per response of sessions counted by ``filters``, in the order they arrived:
    who (pseudonym), what, where on screen, the answer, timings. ``all_items`` includes the
    practice and attention-check items (with their role); otherwise rated items only."""
    sessions = {
        pk: (pseudonym(participant), status)
        for pk, participant, status in Session.objects.filter(study=study, status__in=filters.statuses())
        .values_list("pk", "participant_id", "status")
        .iterator(chunk_size=_CHUNK)
    }
    items = _item_columns(study)
    query = Response.objects.filter(study=study)
    if not all_items:
        query = query.filter(item__role=Item.Role.TEST)
    for pk, session, item, swapped, position, served, answer, canonical, correct, ms, played, created in _pages(query):
        if session not in sessions:
            continue
        participant, status = sessions[session]
        yield {
            "response": pk,
            "participant": participant,
            "session_status": status,
            **items[item, swapped],
            "position": position,
            "answer": answer,
            "canonical": canonical,
            "correct": "" if correct is None else correct,
            "response_ms": ms,
            "played": json.dumps(played, sort_keys=True),
            "served": served.isoformat() if served else "",
            "answered": created.isoformat(),
        }


def _pages(query) -> Iterator[tuple]:
    """``query``'s rows of ``_RESPONSE_COLUMNS`` in id order, ``_CHUNK`` at a time: each page's ids
    from the study's analysis index (keyset paging: the ids after the last one seen), then the
    rows of that range of the primary key. One query over all of them was planned as a hash
    join of every assignment and a sort (4 s on PostgreSQL before the first row at a million),
    and a page in one query as a walk of the primary key past other studies' rows. The sessions'
    statuses are checked by the caller for the same reason."""
    last = None
    while True:
        page = query if last is None else query.filter(id__gt=last)
        ids = list(page.order_by("study_id", "id").values_list("id", flat=True)[:_CHUNK])
        if ids:
            span = query.filter(id__gte=ids[0], id__lte=ids[-1])  # a range of the primary key
            yield from span.order_by("id").values_list(*_RESPONSE_COLUMNS)
        if len(ids) < _CHUNK:
            return
        last = ids[-1]


def _item_columns(study: Study) -> dict[tuple[int, bool], dict]:
    """The item's columns of a response row, per (item, swapped): the slots' systems depend on
    the side the participant saw."""
    kind = kind_of(study)
    columns = {}
    query = Item.objects.filter(study=study).select_related("first__system", "second__system", "sentence")
    for item in query:
        for swapped in (False, True):
            slots = kind.slot_stimuli(item, swapped=swapped)
            columns[item.pk, swapped] = {
                "item": item.pk,
                "item_role": item.role,
                "first_system": item.first.system.slug,
                "second_system": item.second.system.slug if item.second else "",
                **{f"{slot}_system": stimulus.system.slug for slot, stimulus in slots},
                "sentence": item.sentence.key if item.sentence else "",
                "emotion": item.emotion,
                "condition": item.condition,
            }
    return columns


def response_columns(study: Study) -> list[str]:
    """responses.csv's columns, in order (the item's columns depend on the study's kind)."""
    items = _item_columns(study)
    item_columns = list(next(iter(items.values()))) if items else []
    return [
        "response",
        "participant",
        "session_status",
        *item_columns,
        "position",
        "answer",
        "canonical",
        "correct",
        "response_ms",
        "played",
        "served",
        "answered",
    ]


def responses_csv_chunks(study: Study, filters: Filters) -> Iterator[str]:
    """The responses as CSV, in pieces of a few thousand rows: a header, then one row per
    response and nothing else, so that ``pandas.read_csv`` reads it as it is (the study and
    filters that made it: ``responses_metadata``)."""
    out = io.StringIO()
    writer = csv.DictWriter(out, fieldnames=response_columns(study), lineterminator="\n")
    writer.writeheader()
    for n, record in enumerate(response_records(study, filters), start=1):
        writer.writerow(record)
        if n % _CHUNK == 0:
            yield out.getvalue()
            out.seek(0)
            out.truncate()
    yield out.getvalue()


def responses_metadata(study: Study, filters: Filters) -> dict:
    """What made a responses export: ``{"study", "filters"}`` (responses.json starts with them)."""
    return {"study": study.slug, "filters": filters.describe()}


def responses_json_chunks(study: Study, filters: Filters, *, indent: int | None = None) -> Iterator[str]:
    """``{"study", "filters", "responses": [...]}`` as JSON text, in pieces."""
    head = json.dumps(responses_metadata(study, filters), indent=indent)
    yield head[:-1].rstrip() + ', "responses": ['
    piece = []
    for n, record in enumerate(response_records(study, filters)):
        piece.append(("," if n else "") + json.dumps(record))
        if len(piece) == _CHUNK:
            yield "".join(piece)
            piece = []
    yield "".join(piece) + "]}"
