"""Issue 22, item 8 (and issue 21, items 1-3): the admin applies the rules the spec files do, and
an uploaded stimulus is re-encoded like every other, or refused with a message and nothing kept.

Items are saved through the admin's own change form (the study page with its items inline), as
an admin would; each broken item is refused with a message on the field at fault."""

from __future__ import annotations

import html
import re

import pytest
from django.core.files.uploadedfile import SimpleUploadedFile

from evalsite.studies.models import Item, Stimulus, System
from evalsite.studies.normalise import read_normalised
from tests.evalsite.factories import add_stimuli, create_study, make_clip

pytestmark = pytest.mark.django_db


def _inline_post(study, item_fields: dict) -> dict:
    """The study's change form as the admin page posts it, with one new inline item."""
    from django.forms.models import model_to_dict

    data = {k: v for k, v in model_to_dict(study).items() if v is not None and k != "id"}
    existing = list(study.items.order_by("id"))
    data.update({
        "items-TOTAL_FORMS": str(len(existing) + 1), "items-INITIAL_FORMS": str(len(existing)),
        "items-MIN_NUM_FORMS": "0", "items-MAX_NUM_FORMS": "1000",
    })  # fmt: skip
    for n, item in enumerate(existing):
        for name in ("role", "sentence", "emotion", "condition", "first", "second", "expected", "target_ratings"):
            value = (
                getattr(item, f"{name}_id", None) if name in ("sentence", "first", "second") else getattr(item, name)
            )
            data[f"items-{n}-{name}"] = "" if value is None else value
        data[f"items-{n}-id"] = item.pk
        data[f"items-{n}-study"] = study.pk
    n = len(existing)
    base = {
        "role": "test",
        "sentence": "",
        "emotion": "",
        "condition": "av",
        "second": "",
        "expected": [],
        "target_ratings": "5",
    }
    for name, value in {**base, **item_fields}.items():
        data[f"items-{n}-{name}"] = value
    data[f"items-{n}-study"] = study.pk
    return {k: ("on" if v is True else v) for k, v in data.items() if v is not False}


def _errors(page: str) -> str:
    return html.unescape(" ".join(re.findall(r'<ul class="errorlist[^"]*"[^>]*>(.*?)</ul>', page, re.S)))


@pytest.fixture
def stimuli(clip_library, media_root):
    out = add_stimuli(clip_library, systems=["base", "full"], sentences=["s1"], emotions=["happy", "sad"])
    return {(s.system.slug, s.emotion): s for s in out}


@pytest.fixture
def preference(stimuli):
    return create_study(kind="preference", systems=["base", "full"], sentences=["s1"], emotions=["happy"])


@pytest.fixture
def emotion(stimuli):
    return create_study(kind="emotion", systems=["full"], sentences=["s1"], emotions=["happy", "sad"])


def _save(admin_client, study, **fields):
    before = Item.objects.count()
    answer = admin_client.post(f"/admin/studies/study/{study.pk}/change/", _inline_post(study, fields))
    return answer, Item.objects.count() - before


def test_a_good_item_added_in_the_admin_is_kept(admin_client, preference, stimuli):
    answer, added = _save(
        admin_client, preference, first=stimuli["base", "sad"].pk, second=stimuli["full", "sad"].pk, emotion="sad"
    )
    assert answer.status_code == 302 and added == 1, _errors(answer.content.decode())


@pytest.mark.parametrize(
    ("fields", "field", "message"),
    [
        ({"second": ""}, "second", "shows two stimuli"),
        ({"second": "SAME"}, "second", "first stimulus again"),
        ({"role": "trap", "expected": []}, "expected", "answers that pass"),
        ({"role": "gold", "expected": []}, "expected", "among first, second, none"),
        # (The page offers only the kind's answers; a forged one is refused as any bad choice.)
        ({"role": "gold", "expected": ["left"]}, "expected", "Select a valid choice. left is not one"),
        ({"role": "test", "expected": ["first"]}, "expected", "only attention checks"),
    ],
)
def test_a_broken_preference_item_is_refused_naming_the_field(
    admin_client, preference, stimuli, fields, field, message
):
    first = stimuli["base", "happy"].pk
    item = {"first": first, "second": stimuli["full", "happy"].pk, **fields}
    if item["second"] == "SAME":
        item["second"] = first
    answer, added = _save(admin_client, preference, **item)
    page = answer.content.decode()
    assert answer.status_code == 200 and added == 0
    assert message in _errors(page), _errors(page)


@pytest.mark.parametrize(
    ("fields", "message"),
    [
        ({"emotion": ""}, "needs its true emotion"),
        ({"emotion": "sad"}, "made as happy, not sad"),
        ({"emotion": "happy", "second": "OTHER"}, "shows one stimulus"),
    ],
)
def test_a_broken_emotion_item_is_refused(admin_client, emotion, stimuli, fields, message):
    item = {"first": stimuli["full", "happy"].pk, **fields}
    if item.get("second") == "OTHER":
        item["second"] = stimuli["full", "sad"].pk
    answer, added = _save(admin_client, emotion, **item)
    assert answer.status_code == 200 and added == 0 and message in _errors(answer.content.decode())


def test_the_spec_path_refuses_the_same_items(stimuli):
    from evalsite.studies.spec import SpecError

    with pytest.raises(SpecError, match="'expected' must be a list of answers among first, second, none"):
        create_study(
            kind="preference", systems=["base", "full"], sentences=["s1"], emotions=["happy"],
            gold=[{"first": {"system": "base", "sentence": "s1", "emotion": "sad"},
                   "second": {"system": "full", "sentence": "s1", "emotion": "sad"}, "expected": []}],
        )  # fmt: skip


def _upload(admin_client, data: bytes, name: str, modality="av"):
    system = System.objects.get_or_create(slug="uploaded", defaults={"name": "uploaded"})[0]
    form = {"upload": SimpleUploadedFile(name, data), "system": system.pk, "modality": modality, "role": "test"}
    return admin_client.post("/admin/studies/stimulus/add/", form)


def test_an_uploaded_stimulus_is_normalised_and_stored_under_an_opaque_name(admin_client, media_root, tmp_path):
    clip = make_clip(tmp_path / "Our System FINAL take 3.mp4", 0.4)
    answer = _upload(admin_client, clip.read_bytes(), clip.name)
    assert answer.status_code == 302, _errors(answer.content.decode())
    stimulus = Stimulus.objects.get(system__slug="uploaded")
    stored = media_root / stimulus.file.name
    assert "FINAL" not in stimulus.file.name and stored.name == f"{stimulus.public_id}.mp4"
    assert read_normalised(stored) is not None and stimulus.duration == pytest.approx(10 / 25)
    assert sorted(p.name for p in (media_root / "stimuli").iterdir()) == [stored.name]


@pytest.mark.parametrize(
    ("data", "name", "modality", "message"),
    [
        (b"not a video at all", "clip.mp4", "av", "clip.mp4: not a media file ffmpeg can read"),
        (b"plain text", "notes.txt", "av", ".txt"),
        (None, "silent.mp4", "av", "no audio stream"),
    ],
)
def test_a_bad_upload_is_refused_with_a_message_and_nothing_is_kept(
    admin_client, media_root, tmp_path, data, name, modality, message
):
    if data is None:
        data = make_clip(tmp_path / name, 0.4, audio=False).read_bytes()
    answer = _upload(admin_client, data, name, modality)
    assert answer.status_code == 200 and message in _errors(answer.content.decode())
    assert not Stimulus.objects.filter(system__slug="uploaded").exists()
    assert not (media_root / "stimuli").exists() or not [
        p for p in (media_root / "stimuli").iterdir() if p.name.startswith(".") or "clip" in p.name
    ]


@pytest.mark.parametrize(
    ("field", "value", "message"),
    [
        ("completion_url", "javascript:alert(1)", "must be an http or https address"),
        ("completion_url", "https://lab.example/done", "must contain {code}"),
        ("ratings_per_item", str(10**9), "at most 100,000"),
        ("reservation_timeout", str(10**8), "at most 604,800"),
    ],
)
def test_study_settings_follow_the_spec_rules_in_the_admin(admin_client, preference, stimuli, field, value, message):
    from evalsite.studies.models import Study

    Study.objects.filter(pk=preference.pk).update(platform="generic", completion_url="https://lab.example/{code}")
    preference.refresh_from_db()
    item = {"first": stimuli["base", "sad"].pk, "second": stimuli["full", "sad"].pk, "emotion": "sad"}
    data = {**_inline_post(preference, item), field: value}
    answer = admin_client.post(f"/admin/studies/study/{preference.pk}/change/", data)
    assert answer.status_code == 200 and message in _errors(answer.content.decode())
    preference.refresh_from_db()
    assert getattr(preference, field) != (int(value) if value.isdigit() else value)


def test_a_practice_item_showing_a_rated_clip_is_refused(admin_client, preference, stimuli):
    rated = preference.items.get()
    answer, added = _save(
        admin_client, preference, role="practice", first=rated.first_id, second=stimuli["full", "sad"].pk
    )
    assert answer.status_code == 200 and added == 0
    assert "which the study also rates" in _errors(answer.content.decode())
    answer, added = _save(
        admin_client, preference, role="practice", first=stimuli["base", "sad"].pk, second=stimuli["full", "sad"].pk
    )
    assert answer.status_code == 302 and added == 1, _errors(answer.content.decode())
