"""Issue 21, item 4: a study set up in the admin without the docs: starting texts and codes, item
generation with its counts and cost, trapping cards made from the page, the participant link, and
trying the study as a participant in a copy that keeps real data apart.

Everything goes through the admin's pages as a staff member posts them."""

from __future__ import annotations

import html
import math
import re

import pytest

from evalsite.studies.models import Item, Sentence, Study, SynthesisJob, System
from evalsite.studies.spec import DEFAULT_CONSENT
from evalsite.tasks import KINDS
from tests.evalsite.factories import add_stimuli, add_trap, create_study

pytestmark = pytest.mark.django_db


@pytest.fixture
def stimuli(clip_library, media_root):
    return add_stimuli(
        clip_library, systems=["base", "full", "original"], sentences=["p", "s1", "s2"], emotions=["happy", "sad"]
    )


def _errors(page: str) -> str:
    return html.unescape(" ".join(re.findall(r'<ul class="errorlist[^"]*"[^>]*>(.*?)</ul>', page, re.S)))


def _cell(page: str, name: str) -> str:
    return re.search(rf'class="count-{name}">([^<]*)<', page).group(1).split(" ")[0]


def _design(**overrides) -> dict:
    return {
        "systems": ["base", "full", "original"],
        "sentences": ["s1", "s2"],
        "emotions": ["happy", "sad"],
        "conditions": ["av"],
        "ratings_per_item": "10",
        "practice_sentence": "",
        "seconds_per_answer": "5",
        "pay_per_hour": "9",
        "platform_fee_percent": "33",
        **overrides,
    }


def test_a_new_study_starts_closed_with_texts_and_codes(admin_client):
    page = admin_client.get("/admin/studies/study/add/").content.decode()
    first_kind = next(iter(KINDS.values()))
    assert html.escape(DEFAULT_CONSENT) in page
    assert html.escape(first_kind.instructions) in page
    assert re.search(r'name="is_open"[^>]*>', page) and "checked" not in re.search(r'name="is_open"[^>]*>', page)[0]
    codes = re.findall(r'name="code_(?:completed|failed_attention|no_consent)"[^>]*value="([^"]+)"', page)
    assert len(codes) == 3 and len(set(codes)) == 3
    # Every kind's starting text travels with the page, for the kind selector to swap in.
    assert all(html.escape(kind.instructions).replace("&#x27;", "\\u0027") in page or kind.instructions in page
               for kind in KINDS.values())  # fmt: skip


def test_adding_a_study_leads_to_its_item_generation(admin_client):
    data = {
        "slug": "made-here", "title": "Made in the admin", "kind": "realism", "platform": "prolific",
        "ratings_per_item": "10", "items_per_participant": "20", "reservation_timeout": "1800",
        "max_attention_failures": "0", "stopping_rule": "none", "consent_text": DEFAULT_CONSENT,
        "instructions": KINDS["realism"].instructions, "code_completed": "A1", "code_failed_attention": "A2",
        "code_no_consent": "A3", "allow_replay": "on",
        "items-TOTAL_FORMS": "0", "items-INITIAL_FORMS": "0", "items-MIN_NUM_FORMS": "0", "items-MAX_NUM_FORMS": "1000",
    }  # fmt: skip
    answer = admin_client.post("/admin/studies/study/add/", data)
    study = Study.objects.get(slug="made-here")
    assert answer.status_code == 302 and answer["Location"] == f"/admin/studies/study/{study.pk}/generate/"
    assert not study.is_open


def test_the_preview_counts_items_ratings_participants_and_cost(admin_client, stimuli):
    study = create_study(kind="preference", systems=["base", "full"], sentences=["s1"], emotions=["happy"],
                         items_per_participant=5, platform="prolific")  # fmt: skip
    before = list(study.items.values_list("pk", flat=True))
    answer = admin_client.post(f"/admin/studies/study/{study.pk}/generate/", {**_design(), "_preview": "1"})
    page = answer.content.decode()
    assert answer.status_code == 200, _errors(page)
    # 3 pairs of systems x 2 sentences x 2 emotions; 10 ratings each; 5 per participant.
    assert (_cell(page, "items"), _cell(page, "ratings"), _cell(page, "participants")) == ("12", "120", "24")
    clip = stimuli[0].duration
    minutes = (90 + 5 * (2 * clip + 5)) / 60  # briefing, then 5 pairs watched to the end and answered
    assert float(_cell(page, "minutes")) == round(minutes, 1)
    assert float(_cell(page, "cost")) == pytest.approx(24 * minutes / 60 * 9 * 1.33, abs=0.01)
    assert list(study.items.values_list("pk", flat=True)) == before  # a preview writes nothing


def test_generating_replaces_the_items_with_a_practice_on_an_unrated_sentence(admin_client, stimuli, clip_library):
    add_trap(clip_library, system="attention-cards", answer="first")
    study = create_study(kind="preference", systems=["base", "full"], sentences=["s1"], emotions=["happy"])
    design = _design(practice_sentence="p", trapping_cards="on", ratings_per_item="7", _generate="1")
    answer = admin_client.post(f"/admin/studies/study/{study.pk}/generate/", design)
    assert answer.status_code == 302, _errors(answer.content.decode())
    items = study.items.select_related("first__system", "second__system", "first__sentence", "sentence")
    rated = [i for i in items if i.role == Item.Role.TEST]
    assert len(rated) == 12 and {i.target_ratings for i in rated} == {7}
    assert {frozenset((i.first.system.slug, i.second.system.slug)) for i in rated} == {
        frozenset(p) for p in (("base", "full"), ("base", "original"), ("full", "original"))
    }
    assert {(i.sentence.key, i.emotion) for i in rated} == {(s, e) for s in ("s1", "s2") for e in ("happy", "sad")}
    (practice,) = [i for i in items if i.role == Item.Role.PRACTICE]
    assert (practice.first.sentence.key, practice.first.system.slug, practice.second.system.slug) == (
        "p", "base", "full"
    )  # fmt: skip
    (trap,) = [i for i in items if i.role == Item.Role.TRAP]
    assert trap.first.role == "trap" and trap.expected == ["first"] and trap.second is not None
    study.refresh_from_db()
    assert study.ratings_per_item == 7


@pytest.mark.parametrize(
    ("overrides", "message"),
    [
        ({"practice_sentence": "s1"}, "the practice sentence 's1' is also rated"),
        ({"sentences": ["s1", "p"], "systems": ["base", "nowhere"]}, "Select a valid choice"),
        ({"emotions": ["tender"]}, "no stimulus for system 'base', sentence 's1', emotion 'tender'"),
        ({"systems": ["base"]}, "pick at least two systems for a pair"),
    ],
)
def test_a_design_that_cannot_be_served_is_refused_with_its_reason(admin_client, stimuli, overrides, message):
    study = create_study(kind="preference", systems=["base", "full"], sentences=["s1"], emotions=["happy"])
    answer = admin_client.post(f"/admin/studies/study/{study.pk}/generate/", {**_design(**overrides), "_generate": "1"})
    page = html.unescape(answer.content.decode())
    assert answer.status_code == 200 and message in page
    assert study.items.count() == 1  # untouched


def test_missing_trapping_cards_are_made_by_a_job_from_the_page(admin_client, stimuli):
    System.objects.create(slug="voice", name="voice", source=System.Source.SYNTHESIZER)
    study = create_study(kind="emotion", systems=["full"], sentences=["s1"], emotions=["happy"])
    design = _design(systems=["full"], trapping_cards="on", conditions=["av", "audio"])
    page = html.unescape(
        admin_client.post(f"/admin/studies/study/{study.pk}/generate/", {**design, "_generate": "1"}).content.decode()
    )
    assert "no trapping card for 'sad' in av" in page and 'name="_cards"' in page
    answer = admin_client.post(f"/admin/studies/study/{study.pk}/generate/", {**design, "_cards": "1"})
    assert answer.status_code == 200
    job = SynthesisJob.objects.get()
    assert (job.system.slug, job.trap_answers, sorted(job.modalities), job.total) == (
        "voice",
        ["sad"],
        ["audio", "av"],
        2,
    )


def test_items_of_a_study_with_participants_stay(admin_client, stimuli):
    from tests.evalsite.factories import take_study

    study = create_study(kind="preference", systems=["base", "full"], sentences=["s1"], emotions=["happy"])
    take_study(study, "someone", seed=1, answers=1)
    answer = admin_client.post(
        f"/admin/studies/study/{study.pk}/generate/", {**_design(systems=["base", "full"]), "_generate": "1"}
    )
    assert "has participants already" in html.unescape(answer.content.decode())
    assert study.items.count() == 1


def test_the_change_page_gives_the_platform_link_and_the_next_steps(admin_client, stimuli):
    study = create_study(kind="realism", systems=["base"], sentences=["s1"], emotions=["happy"], platform="prolific")
    page = html.unescape(admin_client.get(f"/admin/studies/study/{study.pk}/change/").content.decode())
    link = f"http://testserver/s/{study.slug}/?PROLIFIC_PID={{{{%PROLIFIC_PID%}}}}&STUDY_ID={{{{%STUDY_ID%}}}}"
    assert link + "&SESSION_ID={{%SESSION_ID%}}" in page
    assert f"/admin/studies/study/{study.pk}/generate/" in page and f"/admin/studies/study/{study.pk}/try/" in page
    Study.objects.filter(pk=study.pk).update(platform="generic", completion_url="https://lab.example/{code}")
    page = admin_client.get(f"/admin/studies/study/{study.pk}/change/").content.decode()
    assert f"http://testserver/s/{study.slug}/?participant=PARTICIPANT_ID" in page


def test_trying_a_study_uses_a_copy_that_only_staff_can_take(admin_client, client, stimuli):
    study = create_study(kind="realism", systems=["base"], sentences=["s1"], emotions=["happy"])
    assert admin_client.get(f"/admin/studies/study/{study.pk}/try/").status_code == 405
    answer = admin_client.post(f"/admin/studies/study/{study.pk}/try/")
    copy = Study.objects.get(dry_run_of=study)
    assert answer.status_code == 302 and answer["Location"] == f"/s/{copy.slug}/?participant=try-admin"
    assert (copy.copy_purpose, copy.is_open, copy.platform, copy.completion_url) == ("try", False, "generic", "")
    assert copy.items.count() == study.items.count()
    body = {"participant_id": "try-admin", "consent": True, "browser_key": "k" * 20}
    url = f"/api/v1/studies/{copy.slug}/sessions"
    assert admin_client.post(url, body, content_type="application/json").status_code == 201
    refused = client.post(url, {**body, "participant_id": "someone"}, content_type="application/json")
    assert refused.status_code == 409 and refused.json()["error"] == "study_closed"
    assert not study.sessions.exists()  # the real study has no trace of the try
    assert "is closed" not in admin_client.get(f"/s/{copy.slug}/").content.decode()
    # A dry run's copy is for its simulated raters: staff cannot take it either.
    Study.objects.filter(pk=copy.pk).update(copy_purpose="dry run")
    refused = admin_client.post(url, {**body, "participant_id": "try-2"}, content_type="application/json")
    assert refused.status_code == 409 and refused.json()["error"] == "study_closed"


def test_synthesis_jobs_take_ticked_boxes_and_leave_out_the_check_systems(admin_client, stimuli):
    voice = System.objects.create(slug="voice", name="voice", source=System.Source.SYNTHESIZER)
    System.objects.create(slug="attention-cards", name="cards", source=System.Source.SYNTHESIZER)
    page = admin_client.get("/admin/studies/synthesisjob/add/").content.decode()
    assert 'type="checkbox" name="emotions" value="tender"' in page
    assert 'type="checkbox" name="modalities" value="audio"' in page
    assert ">voice<" in page and ">attention-cards<" not in page
    sentences = [str(pk) for pk in Sentence.objects.filter(key__in=["s1", "s2"]).values_list("pk", flat=True)]
    data = {"system": voice.pk, "sentences": sentences, "emotions": ["happy", "sad", "tender"],
            "modalities": ["av", "audio"], "trap_answers": ["3"], "size": "128"}  # fmt: skip
    assert admin_client.post("/admin/studies/synthesisjob/add/", data).status_code == 302
    job = SynthesisJob.objects.get()
    assert (job.emotions, job.modalities, job.trap_answers) == (["happy", "sad", "tender"], ["av", "audio"], ["3"])
    assert job.total == (2 * 3 + 1) * 2
    refused = admin_client.post("/admin/studies/synthesisjob/add/", {**data, "sentences": [], "trap_answers": []})
    assert refused.status_code == 200 and "choose the sentences to synthesize" in _errors(refused.content.decode())


def test_the_sentence_action_leaves_out_the_check_systems(admin_client, stimuli):
    System.objects.create(slug="voice", name="voice", source=System.Source.SYNTHESIZER)
    System.objects.create(slug="attention-cards", name="cards", source=System.Source.SYNTHESIZER)
    System.objects.create(slug="broken-clips", name="broken", source=System.Source.SYNTHESIZER)
    pk = Sentence.objects.get(key="s1").pk
    admin_client.post("/admin/studies/sentence/", {"action": "synthesize", "_selected_action": [pk]})
    assert list(SynthesisJob.objects.values_list("system__slug", flat=True)) == ["voice"]


def test_an_estimate_matches_a_hand_count():
    """``estimate`` against the arithmetic of a small design, independently of the page."""
    from types import SimpleNamespace

    from evalsite.studies.generate import Design, estimate

    clip = SimpleNamespace(duration=3.0)
    items = [{"role": "test", "first": clip, "second": None}] * 7 + [{"role": "trap", "first": clip, "second": None}]
    study = SimpleNamespace(items_per_participant=4)
    design = Design(systems=[], sentences=[], emotions=[], conditions=[], ratings_per_item=6,
                    seconds_per_answer=4, pay_per_hour=12, platform_fee_percent=50)  # fmt: skip
    got = estimate(study, design, items)
    participants = math.ceil(7 * 6 / 4)  # 42 ratings, 4 a participant
    minutes = (90 + 4 * 7 + 7) / 60
    assert (got.rated_items, got.checks, got.ratings, got.participants) == (7, 1, 42, participants)
    assert got.minutes == round(minutes, 1) and got.cost == round(participants * minutes / 60 * 12 * 1.5, 2)
