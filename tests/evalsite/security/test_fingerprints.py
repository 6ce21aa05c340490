"""Participants cannot tell systems apart from anything but what they watch (issue 22, item 4).

The demo's stimuli (the default actor's recordings as "original", and syntheses, built by the
demo's own code on the small corpus) are fetched through the participant's media URLs, and every
feature a participant's browser can read without playing them is collected: the URL, every
response header, the container's tags, the codecs, the size and the duration. Within each item
(a sentence in an emotion and a modality, across systems) those features must not identify the
system: a classifier trained on them is at chance, and nothing but the duration (by less than a
frame) may differ at all.
"""

from __future__ import annotations

import re
import subprocess
from collections import defaultdict

import imageio_ffmpeg
import numpy as np
import pytest
from django.db import connection
from django.test import Client
from django.urls import reverse

from evalsite.demo.build import AAM_KINDS, demo_stimuli
from evalsite.studies.models import Stimulus


def container_tags(path) -> str:
    """ffmpeg's report of the file with the path taken out: tags, handlers, codecs, rates."""
    report = subprocess.run(
        [imageio_ffmpeg.get_ffmpeg_exe(), "-hide_banner", "-i", str(path)], capture_output=True, text=True
    ).stderr
    report = report.replace(str(path), "FILE")
    return re.sub(r"Duration: \S+ .*", "", report)  # the duration is compared on its own below


def video_rate(report: str) -> list[int]:
    """The video stream's bit rate (kb/s) in ffmpeg's report; [] for audio. (AAC's rate follows
    the sound, as a listener hears it; ffmpeg's encoder has no constant-rate mode.)"""
    return [int(rate) for rate in re.findall(r"Stream #.*Video: .*?, (\d+) kb/s", report)]


def features(client: Client, stimulus: Stimulus) -> dict:
    url = reverse("stimulus-media", args=[stimulus.public_id])  # as the participant API gives it
    response = client.get(url)
    assert response.status_code == 200, url
    body = b"".join(response.streaming_content)
    headers = {k: v for k, v in response.headers.items() if k.lower() not in ("date",)}
    return {
        "url_shape": re.sub(r"[A-Za-z0-9_-]{16,}", "ID", url),
        "headers": tuple(sorted((k, v if k != "Content-Length" else "") for k, v in headers.items())),
        "container": re.sub(r", \d+ kb/s", "", container_tags(stimulus.file.path)),
        "video_rate": video_rate(container_tags(stimulus.file.path)),
        "size": len(body),
        "duration": stimulus.duration,
    }


def leave_one_out_accuracy(rows: list[tuple[tuple, str]]) -> float:
    """1-nearest-neighbour on the features (exact matches first, ties broken against the truth):
    how often the system is named from everything but the clip's content."""
    hits = 0
    for i, (feature, system) in enumerate(rows):
        others = [(f, s) for j, (f, s) in enumerate(rows) if j != i]
        distance = [sum(a != b for a, b in zip(feature, f, strict=True)) for f, _ in others]
        nearest = [s for (f, s), d in zip(others, distance, strict=True) if d == min(distance)]
        # A guess among tied neighbours is right as often as that system is among them.
        hits += nearest.count(system) / len(nearest)
    return hits / len(rows)


@pytest.mark.slow
@pytest.mark.django_db
# The files and their headers do not depend on the database; one run (a minute of synthesis)
# checks them, and the PostgreSQL run's time goes to what does. Skipped before the fixtures are
# made: the small corpus and voice alone take half a minute.
@pytest.mark.skipif(connection.vendor != "sqlite", reason="media fingerprints are checked on SQLite")
def test_demo_stimuli_do_not_identify_their_system(small_corpus, small_voice, media_root, settings):
    from evalsite.demo.build import demo_studies
    from evalsite.studies.models import Study

    voices = dict.fromkeys(AAM_KINDS, small_voice)
    first = demo_stimuli(corpus_dir=small_corpus[0], voices=voices, size=160)
    demo_studies(first["sentences"])
    # The demo build is idempotent (on PostgreSQL, tests/evalsite/test_demo_setup.py checks it).
    n = Stimulus.objects.count()
    again = demo_stimuli(corpus_dir=small_corpus[0], voices=voices, size=160)
    demo_studies(again["sentences"])
    assert first["stimuli_made"] == n > 0 and again["stimuli_made"] == 0
    assert Stimulus.objects.count() == n and Study.objects.count() == 3
    client = Client()
    items = defaultdict(list)
    for stimulus in Stimulus.objects.filter(role=Stimulus.Role.TEST).select_related("system", "sentence"):
        items[(stimulus.sentence.key, stimulus.emotion, stimulus.modality)].append(stimulus)
    assert len(items) >= 12 and all(len(group) >= 2 for group in items.values())
    rows = []
    for key, group in items.items():
        seen = [features(client, s) for s in group]
        for name in ("url_shape", "headers", "container", "size"):
            values = {repr(f[name]) for f in seen}
            assert len(values) == 1, (key, name, {s.system.slug: f[name] for s, f in zip(group, seen, strict=True)})
        # The video stream's size within the equal files: constant-rate.
        for rates in zip(*(f["video_rate"] for f in seen), strict=True):
            assert max(rates) <= 1.05 * min(rates), (key, rates)
        durations = [f["duration"] for f in seen]
        assert max(durations) - min(durations) <= 1 / 25 + 1e-6, (key, durations)
        for stimulus, f in zip(group, seen, strict=True):
            rows.append(
                (
                    (key, f["url_shape"], f["headers"], f["container"], f["size"], round(f["duration"], 3)),
                    stimulus.system.slug,
                )
            )
    # Within an item every system's features are the same, so a classifier is at chance: the
    # share of the most common system among an item's stimuli, at best.
    by_item = defaultdict(list)
    for feature, system in rows:
        by_item[feature[0]].append(system)
    chance = np.mean([max(s.count(x) for x in s) / len(s) for s in by_item.values()])
    assert leave_one_out_accuracy(rows) <= chance + 0.05


@pytest.mark.django_db
def test_two_systems_files_given_in_different_forms_are_served_alike(tmp_path, media_root):
    """The reported leaks, on both databases: one system's files tagged, as WAV and as MP4 with a
    bigger picture budget; the other's plain, as M4A. Served, they cannot be told apart."""
    from evalsite.studies.models import Sentence, System
    from evalsite.studies.services import stimulus_create
    from tests.evalsite.factories import make_clip

    ffmpeg = imageio_ffmpeg.get_ffmpeg_exe()
    sentence = Sentence.objects.create(key="s1", text="A sentence.")
    tagged_video = tmp_path / "original.mp4"
    plain = make_clip(tmp_path / "plain.mp4", 1.0, colour=(200, 40, 40))
    source = make_clip(tmp_path / "source.mp4", 1.0, colour=(40, 200, 40))
    subprocess.run(
        [ffmpeg, "-loglevel", "error", "-y", "-i", str(source), "-c:v", "libx264", "-crf", "0", "-c:a", "copy",
         "-metadata", "title=ORIGINAL FOOTAGE", "-metadata", "comment=camera A", str(tagged_video)],
        check=True,
    )  # fmt: skip
    wav, m4a = tmp_path / "original.wav", tmp_path / "synthetic.m4a"
    subprocess.run([ffmpeg, "-loglevel", "error", "-y", "-i", str(source), "-vn", str(wav)], check=True)
    subprocess.run([ffmpeg, "-loglevel", "error", "-y", "-i", str(plain), "-vn", "-c:a", "aac", str(m4a)], check=True)
    original = System.objects.create(slug="original", name="original")
    synthetic = System.objects.create(slug="full", name="full")
    made = {
        ("original", "av"): stimulus_create(path=tagged_video, system=original, sentence=sentence, modality="av"),
        ("full", "av"): stimulus_create(path=plain, system=synthetic, sentence=sentence, modality="av"),
        ("original", "audio"): stimulus_create(path=wav, system=original, sentence=sentence, modality="audio"),
        ("full", "audio"): stimulus_create(path=m4a, system=synthetic, sentence=sentence, modality="audio"),
    }
    client = Client()
    for modality in ("av", "audio"):
        a, b = (features(client, made[system, modality]) for system in ("original", "full"))
        for name in ("url_shape", "headers", "container", "size"):
            assert a[name] == b[name], (modality, name, a[name], b[name])
        assert abs(a["duration"] - b["duration"]) <= 1 / 25 + 1e-6
        assert "ORIGINAL" not in a["container"] and "camera" not in a["container"]
