"""Writes for participation: start or resume a session, serve the next item, record a response,
complete, log playback events. Each raises an ``ApiError`` before writing anything when the
request is not acceptable, so nothing is recorded on any error. Each runs in one transaction,
except two that write independent values: serving the next item to a live session (its first
showing, the session's ``last_seen``), and recording an answer from one (the answer with the next
item's first showing, all or nothing, then ``last_seen``).
"""

from __future__ import annotations

import datetime as dt
import secrets
from dataclasses import dataclass

import numpy as np
from django.db import transaction
from django.db.models import F
from django.utils import timezone

from evalsite.core.errors import BadRequest, Conflict, NotFound
from evalsite.participation import assignment as alloc
from evalsite.participation import ratelimit, resume, rows, rules
from evalsite.participation.models import Assignment, PlaybackEvent, Response, Session
from evalsite.participation.signals import session_finished
from evalsite.studies.models import Item, Study
from evalsite.tasks import kind_of

# Browsers report playback to about a frame; a clip counts as watched within this much of its end.
PLAY_TOLERANCE = 0.25
MAX_PARTICIPANT_ID = 200
ID_BLANKS = " \t\n\r"


@dataclass
class SessionStart:
    session: Session
    resumed: bool


def _now(now: dt.datetime | None) -> dt.datetime:
    return now if now is not None else timezone.now()


def _lock_study(study: Study) -> Study:
    """Serialise allocation per study: a row lock on PostgreSQL; SQLite's IMMEDIATE
    transactions already serialise every writer."""
    return rows.lock_study(study)


def session_start(
    *,
    study: Study,
    participant_id: str,
    consent: bool,
    platform: dict | None = None,
    user_agent: str = "",
    now: dt.datetime | None = None,
    seed: int | None = None,
    browser_key: str | None = None,
    resume_code: str | None = None,
    simulated: bool = False,
    staff: bool = False,
) -> SessionStart:
    """Start a participant's session (or resume their unfinished one) and assign its items.

    A dry run's copy of a study takes only ``simulated`` raters (the design page's), a try copy
    only ``staff`` (trying the study as a participant), neither ever a participant, whatever its
    ``is_open`` says.

    An unfinished session resumes only for proof that the request comes from its participant
    (``browser_key``, ``resume_code`` or Prolific's ``SESSION_ID``: resume.py). A participant who
    declines consent gets a session in status ``no_consent`` and no items; it blocks nothing, so
    someone declining with another's id cannot lock them out, and a later start with consent
    takes its place. Raises ``Conflict`` for a second participation, a session open elsewhere, a
    closed or a full study.
    """
    now = _now(now)
    # (Blanks are the four of ID_BLANKS, as the request schema's pattern says: Python's own
    # strip() would also take characters that JSON Schema's \s does not.)
    if not isinstance(participant_id, str) or not participant_id.strip(ID_BLANKS) or "\x00" in participant_id:
        raise BadRequest("participant_id must be a non-empty string", code="invalid_participant")
    participant_id = participant_id.strip(ID_BLANKS)
    if len(participant_id) > MAX_PARTICIPANT_ID:
        raise BadRequest(f"participant_id is longer than {MAX_PARTICIPANT_ID} characters", code="invalid_participant")
    if not isinstance(consent, bool):
        raise BadRequest("consent must be true or false", code="invalid_consent")
    for name, value in (("browser_key", browser_key), ("resume_code", resume_code)):
        if value is not None and (not isinstance(value, str) or not 0 < len(value) <= resume.MAX_KEY):
            raise BadRequest(f"{name} must be a string of 1 to {resume.MAX_KEY} characters", code=f"invalid_{name}")
    platform = platform or {}
    if not isinstance(platform, dict) or not all(
        isinstance(v, str | int) and "\x00" not in str(k) + str(v) for k, v in platform.items()
    ):
        raise BadRequest("platform must be an object of strings", code="invalid_platform")
    # The study's fixed items are read before its lock is taken: every start waits for that lock.
    fixed = _fixed_items(study) if consent else (None, [])
    with transaction.atomic():
        study = _lock_study(study)
        existing = rows.session_of(study, participant_id)
        if existing is not None and existing.status == Session.Status.NO_CONSENT:
            if not consent:
                return SessionStart(existing, resumed=True)  # declined again: the same answer
            existing.delete()  # a decline holds nothing (no items, no answers): consent replaces it
            existing = None
        if existing is not None:
            prolific = study.platform == Study.Platform.PROLIFIC
            proven = resume.may_resume(
                existing, key=browser_key, code=resume_code, platform=platform, prolific=prolific
            )
            if not existing.is_active:
                # A finished participant back with proof gets their code again (a lost code or
                # redirect must not cost them their reward); without proof, nothing.
                if proven:
                    return SessionStart(existing, resumed=True)
                raise Conflict(
                    f"participant {participant_id!r} has already taken part in this study; to see the "
                    "completion code again, open the study in the browser you took part in, or enter "
                    "the resume code shown at the top of its page",
                    code="already_participated",
                )
            if not proven:
                raise Conflict(
                    "this participant has a session open in another browser: continue it there, or enter "
                    "the resume code shown on that page",
                    code="session_elsewhere",
                )
            # Back after its places lapsed (or, never shown an item, after the provisional time):
            # they are checked for room before last_seen makes them live again, as on `next`.
            _reclaim(existing, study, now)
            existing.last_seen = now
            existing.save(update_fields=["last_seen"])
            return SessionStart(existing, resumed=True)
        if not study.accepts(simulated=simulated, staff=staff):
            raise Conflict(f"study {study.slug!r} is closed", code="study_closed")
        seed = secrets.randbits(63) if seed is None else seed
        session = Session(
            study=study,
            participant_id=participant_id,
            platform={str(k): str(v) for k, v in platform.items()},
            seed=seed,
            user_agent=user_agent[:400],
            started=now,
            last_seen=now,
            browser_key_hash=resume.key_hash(browser_key) if browser_key else "",
        )
        if not consent:
            session.status = Session.Status.NO_CONSENT
            session.finished = now
            session.save()
            return SessionStart(session, resumed=False)
        if not simulated:
            ratelimit.check_provisional(study, now)
        rng = np.random.default_rng(seed)
        # Adaptive assignment: items whose question is settled (analysis/stopping.py) get no one new.
        settled = set(study.settled_items) if study.adaptive_assignment else frozenset()
        chosen = alloc.choose_items(alloc.item_fills(study, now), study.items_per_participant, rng, exclude=settled)
        if not chosen:
            raise Conflict(f"study {study.slug!r} has all the ratings it needs", code="study_full")
        rows.insert(session)
        _assign(session, chosen, *fixed, rng)
        return SessionStart(session, resumed=False)


def _fixed_items(study: Study) -> tuple[Item | None, list[Item]]:
    """The study's practice item (or None) and its attention checks, in id order."""
    fixed = rows.fixed_items(study)
    practice = next((item for item in fixed if item.role == Item.Role.PRACTICE), None)
    return practice, [item for item in fixed if item.is_attention_check]


def _assign(
    session: Session, chosen: list[alloc.Fill], practice: Item | None, checks: list[Item], rng: np.random.Generator
) -> None:
    """Practice first, then the chosen items and the attention ``checks`` in a seeded random
    order (an attention check is never the very first rated item)."""
    study = session.study
    balanced = kind_of(study).counterbalanced
    rated = [(fill.item_id, alloc.choose_swapped(fill, rng) if balanced else False) for fill in chosen]
    rated = [rated[i] for i in rng.permutation(len(rated))]
    for check in checks:
        position = int(rng.integers(1, len(rated) + 1))
        rated.insert(position, (check.id, bool(rng.random() < 0.5) if balanced else False))
    if practice is not None:
        rated.insert(0, (practice.id, False))
    rows.insert_many(
        [
            Assignment(session=session, item_id=item_id, position=i, swapped=swapped)
            for i, (item_id, swapped) in enumerate(rated)
        ]
    )


def _require_active(session: Session) -> None:
    if not session.is_active:
        raise Conflict(f"this session is {session.get_status_display()}", code="session_finished")


def _reclaim(session: Session, study: Study, now: dt.datetime) -> None:
    """A session back after its reservations lapsed: keep each unanswered item only if it still
    has room with the others' ratings and live reservations counted; withdraw (and where
    possible replace) the rest. Must run before the session's ``last_seen`` is renewed."""
    if not alloc.lapsed(session, now):
        return
    pending = session.assignments.select_related("item", "session__study").filter(
        rules.pending_q(), item__role=Item.Role.TEST
    )
    for assignment in pending.order_by("position"):
        if not alloc.has_room(assignment, now):
            assignment.withdrawn = True
            assignment.save(update_fields=["withdrawn"])
            _replace(session, study, now)


# How stale a live session's ``last_seen`` may be, as a fraction of the reservation time-out and
# at most 10 s: writing it on every request was two of an answer's thirteen statements. A lag of
# 5% shortens nobody's reservation by more than that, and the allocator and the returning
# session read the same stored time, so they agree on whether it lapsed.
TOUCH_LAG = 0.05
MAX_TOUCH_LAG = dt.timedelta(seconds=10)


def _touch(session: Session, now: dt.datetime) -> None:
    """Renew the session's ``last_seen`` unless it is already recent enough (see TOUCH_LAG)."""
    lag = min(MAX_TOUCH_LAG, dt.timedelta(seconds=TOUCH_LAG * session.study.reservation_timeout))
    if now - session.last_seen < lag:
        return
    session.last_seen = now
    rows.save_fields(session, "last_seen")


def current_assignment(session: Session, now: dt.datetime | None = None) -> Assignment | None:
    """The assignment to show now (serving it if new); see :func:`current_and_upcoming`."""
    return current_and_upcoming(session, now, upcoming=0)[0]


def current_and_upcoming(
    session: Session, now: dt.datetime | None = None, upcoming: int = 1
) -> tuple[Assignment | None, list[Assignment]]:
    """The assignment to show now (serving it if new), and the next ``upcoming`` after it.

    Both come from one query, as the page preloads the next item's clips with every ``next``.
    When a participant returns after their reservations lapsed, an item that filled up meanwhile
    is withdrawn from them and, where possible, replaced by another item with room.
    """
    now = _now(now)
    _require_active(session)
    if alloc.lapsed(session, now):
        # Only a session back after its time-out competes with the allocator for places.
        with transaction.atomic():
            _reclaim(session, _lock_study(session.study), now)
            return _serve(session, now, upcoming)
    # The ordinary path takes no lock and needs no transaction: it reads, then writes at most
    # two independent single-row values (the item's first showing and the session's last).
    return _serve(session, now, upcoming)


def _serve(session: Session, now: dt.datetime, upcoming: int) -> tuple[Assignment | None, list[Assignment]]:
    return _show(session, rows.assignments(session, limit=1 + upcoming), now)


def _show(session: Session, pending: list[Assignment], now: dt.datetime) -> tuple[Assignment | None, list[Assignment]]:
    """Serve the first of ``pending`` (the session's pending assignments in order) if it is new,
    renew the session's ``last_seen``; the first and the rest."""
    current = pending[0] if pending else None
    if current is not None and current.served is None:
        current.served = now
        rows.save_fields(current, "served")
    if current is not None and session.first_served is None:
        # Its reservations stop being provisional (see Session.first_served); last_seen with it.
        session.first_served = session.last_seen = now
        rows.save_fields(session, "first_served", "last_seen")
    _touch(session, now)
    return current, pending[1:]


def _replace(session: Session, study: Study, now: dt.datetime) -> None:
    """Append one item with room that the session has not had, if there is one."""
    rng = np.random.default_rng([session.seed, session.assignments.count()])
    mine = set(session.assignments.values_list("item_id", flat=True))
    chosen = alloc.choose_items(alloc.item_fills(study, now, exclude_session=session), 1, rng, exclude=mine)
    if chosen:
        last = session.assignments.order_by("-position").values_list("position", flat=True).first()
        swapped = alloc.choose_swapped(chosen[0], rng) if kind_of(study).counterbalanced else False
        Assignment.objects.create(session=session, item_id=chosen[0].item_id, position=last + 1, swapped=swapped)


def _validated_body(item, answer, response_ms, played) -> tuple[int, str, int, dict[str, float]]:
    if isinstance(item, bool) or not isinstance(item, int):
        raise BadRequest("item must be an item id (an integer)", code="invalid_item")
    if isinstance(response_ms, bool) or not isinstance(response_ms, int) or not 0 <= response_ms <= 86_400_000:
        raise BadRequest("response_ms must be an integer number of milliseconds", code="invalid_response_ms")
    if not isinstance(played, dict) or not all(
        isinstance(k, str) and isinstance(v, int | float) and not isinstance(v, bool) and v >= 0
        for k, v in played.items()
    ):
        raise BadRequest("played must map each slot to the seconds played", code="invalid_played")
    return item, answer, response_ms, {k: float(v) for k, v in played.items()}


@dataclass
class RecordedResponse:
    """A stored answer, and what :func:`current_and_upcoming` would return right after it."""

    response: Response
    progress: dict  # the session's progress with this answer counted (selectors.progress)
    current: Assignment | None  # the next item to show, served; None when all are answered
    upcoming: list[Assignment]  # the one after it (for preloading), or none


# Items read after the one answered: the next to show and the one after it, to preload.
_FOLLOWING = 2


def response_record(
    *, session: Session, item, answer, response_ms, played, now: dt.datetime | None = None
) -> RecordedResponse:
    """Record the answer to the item being shown; refuse anything else before writing.

    Raises ``BadRequest`` (malformed, not assigned, not a choice, answered sooner than the clips
    allow), ``Conflict`` (answered already, not the current item, place lost). The answer and
    its acknowledgement (the progress) come from one write that stores all of it or nothing, so
    a failing database never leaves an answer stored without it. The next item is served by the
    same write, so the participant's page needs no ``next`` request between items.
    """
    now = _now(now)
    item_id, answer, response_ms, played = _validated_body(item, answer, response_ms, played)
    _require_active(session)
    if alloc.lapsed(session, now):
        return _record_after_lapse(session, item_id, answer, response_ms, played, now)
    # No lock: the write stores nothing unless the assignment is still unanswered, so of two
    # copies of one request only the first is stored, and the second is told so.
    response, following = _answerable(session, item_id, answer, response_ms, played, now)
    shown = following[0] if following else None
    progress = _store(session, response, serve=shown if shown is not None and shown.served is None else None, now=now)
    _touch(session, now)
    return RecordedResponse(response, progress, shown, following[1:])


def _record_after_lapse(session: Session, item_id: int, answer, response_ms, played, now) -> RecordedResponse:
    """``response_record`` for a session back after its reservations lapsed: someone else may
    have taken the item's place meanwhile, which only the study's lock can settle. Then the item
    is withdrawn (and replaced if another has room) and the answer is not recorded."""
    with transaction.atomic():
        _lock_study(session.study)
        response, _ = _answerable(session, item_id, answer, response_ms, played, now, lock=True)
        found = response.assignment
        _reclaim(session, session.study, now)
        found.refresh_from_db(fields=["withdrawn"])
        place_lost = found.withdrawn
        if place_lost:
            _touch(session, now)
        else:
            progress = _store(session, response, serve=None, now=now)
            current, upcoming = _serve(session, now, upcoming=_FOLLOWING - 1)  # after the reclaim's changes
    if place_lost:
        raise Conflict(
            f"item {item_id} went to another participant while this session was away; go on with the next",
            code="reservation_expired",
        )
    return RecordedResponse(response, progress, current, upcoming)


def _answerable(
    session: Session, item_id: int, answer, response_ms: int, played: dict, now: dt.datetime, lock: bool = False
) -> tuple[Response, list[Assignment]]:
    """The (unsaved) response to the assignment being shown, if that is ``item_id``'s and may be
    answered now, and the pending assignments after it, in order. Raises otherwise, having
    written nothing. ``lock`` holds the rows until the transaction ends."""
    kind = kind_of(session.study)
    # This item's assignment first, then the first pending ones: enough to tell whether it is
    # the one being shown, and to serve the next.
    candidates = rows.assignments(session, item_id=item_id, limit=1 + _FOLLOWING, for_update=lock)
    found = candidates[0] if candidates and candidates[0].item_id == item_id else None
    if found is None or found.withdrawn:
        raise Conflict(f"item {item_id} is not assigned to this session", code="item_not_assigned")
    if found.answered is not None:
        raise Conflict(f"item {item_id} has been answered already", code="already_answered")
    # The item being shown is the pending one placed first.
    current = min((row for row in candidates if row.answered is None), key=lambda row: row.position)
    if found.served is None or current.pk != found.pk:
        raise Conflict(f"item {item_id} is not the item being shown", code="out_of_order")
    canonical = kind.canonical(kind.validate(answer), swapped=found.swapped)
    _check_watched(kind, found, played, now)
    response = Response.answering(
        found,
        answer=answer,
        canonical=canonical,
        correct=(canonical in found.item.expected) if found.item.is_attention_check else None,
        response_ms=response_ms,
        played=played,
        created=now,
    )
    return response, candidates[1:]


def _store(session: Session, response: Response, serve: Assignment | None, now: dt.datetime) -> dict:
    """Write ``response`` (serving ``serve``, if given, with it); the progress with it counted.
    Raises ``Conflict`` if its assignment was answered or withdrawn since it was read."""
    found = response.assignment
    progress = rows.record_answer(
        response, count=found.item.role == Item.Role.TEST, serve=serve, session=session, now=now
    )
    if progress is None:
        # A copy of this request got there first, or (rarer) a returning copy withdrew the item.
        again = rows.assignments(session, item_id=found.item_id, limit=1)
        if again and again[0].item_id == found.item_id and again[0].withdrawn:
            raise Conflict(f"item {found.item_id} went to another participant", code="reservation_expired")
        raise Conflict(f"item {found.item_id} has been answered already", code="already_answered")
    return progress


def _check_watched(kind, found: Assignment, played: dict[str, float], now: dt.datetime) -> None:
    """Must-watch: every clip played to its end, and no sooner than the clips' length since shown."""
    slots = kind.slot_stimuli(found.item, swapped=found.swapped)
    for slot, stimulus in slots:
        if played.get(slot, 0.0) < stimulus.duration - PLAY_TOLERANCE:
            raise Conflict(
                f"the {slot} clip was played for {played.get(slot, 0.0):.1f} s of {stimulus.duration:.1f} s: "
                "watch it to the end before answering",
                code="not_watched",
            )
    longest = max(stimulus.duration for _, stimulus in slots)
    elapsed = (now - found.served).total_seconds()
    if elapsed < longest - PLAY_TOLERANCE:
        raise Conflict(
            f"answered {elapsed:.1f} s after the item was shown, but its clip lasts {longest:.1f} s",
            code="answered_too_soon",
        )


@dataclass
class Completion:
    code: str
    redirect_url: str
    status: str


def completion_for(session: Session) -> Completion:
    study = session.study
    code = {
        Session.Status.COMPLETED: study.code_completed,
        Session.Status.FAILED_ATTENTION: study.code_failed_attention,
        Session.Status.NO_CONSENT: study.code_no_consent,
        Session.Status.EXPIRED: study.code_expired or study.code_no_consent,
    }[session.status]
    template = study.completion_url or (
        "https://app.prolific.com/submissions/complete?cc={code}" if study.platform == Study.Platform.PROLIFIC else ""
    )
    return Completion(
        code=code, redirect_url=template.replace("{code}", code) if template else "", status=session.status
    )


def session_complete(*, session: Session, now: dt.datetime | None = None) -> Completion:
    """Finish a session whose items are all answered; the attention checks choose the code.

    A session that answered no rated item (its places all went to others while it was away,
    with none to replace them) did not complete the study: it ends ``expired``, with that code.

    Idempotent: a finished session gets its code again (a lost redirect must not cost a
    participant their reward).
    """
    now = _now(now)
    with transaction.atomic():
        # The session's row only: locking the joined study too would queue every completion
        # behind the session starts, which hold the study's row while they allocate.
        session = rows.lock_session(session)
        if session.is_active:
            remaining, failures = rows.completion_counts(session)
            if remaining:
                raise Conflict(f"{remaining} item(s) are still to be answered", code="not_finished")
            failed = failures > session.study.max_attention_failures
            rated = session.assignments.filter(rules.answered_q(), item__role=Item.Role.TEST).exists()
            if not rated:
                session.status = Session.Status.EXPIRED
            elif failed:
                session.status = Session.Status.FAILED_ATTENTION
                _take_back_ratings(session)
            else:
                session.status = Session.Status.COMPLETED
            session.finished = now
            session.last_seen = now
            rows.save_fields(session, "status", "finished", "last_seen")
            finished = session
            transaction.on_commit(lambda: session_finished.send(sender=Session, session=finished))
        return completion_for(session)


def _take_back_ratings(session: Session) -> None:
    """A session that failed its attention checks stops counting: its items have room again."""
    rated = session.assignments.filter(rules.answered_q(), item__role=Item.Role.TEST)
    for item_id, swapped in rated.values_list("item_id", "swapped"):
        Item.objects.filter(pk=item_id).update(
            complete_ratings=F("complete_ratings") - 1, complete_swapped=F("complete_swapped") - int(swapped)
        )


PLAYBACK_EVENTS = ("error", "stalled", "play", "ended")


def playback_event_record(*, session: Session, item, slot, event, detail, now: dt.datetime | None = None) -> None:
    """Log what the browser reported about playback (errors above all)."""
    if event not in PLAYBACK_EVENTS:
        raise BadRequest(f"event {event!r} is not one of {', '.join(PLAYBACK_EVENTS)}", code="invalid_event")
    # (PostgreSQL text cannot hold NUL characters; they are refused here, not failed on there.)
    if not isinstance(detail, str) or not isinstance(slot, str) or len(slot) > 10 or "\x00" in detail + slot:
        raise BadRequest("slot and detail must be strings", code="invalid_event")
    item_obj = None
    if item is not None:
        if isinstance(item, bool) or not isinstance(item, int):
            raise BadRequest("item must be an item id", code="invalid_item")
        found = session.assignments.filter(item_id=item).select_related("item").first()
        if found is None:
            raise NotFound(f"item {item} is not assigned to this session", code="item_not_assigned")
        item_obj = found.item
    PlaybackEvent.objects.create(
        session=session, item=item_obj, slot=slot, event=event, detail=detail[:2000], created=_now(now)
    )
