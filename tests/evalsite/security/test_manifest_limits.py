"""Stimulus manifests checked against the models' rules before anything is imported (issue 22,
item 8 for ``import_stimuli``): duplicate rows, names with markup, keys with slashes, and the shape
docs/stimuli.md shows (a new sentence's text on its first row only)."""

from __future__ import annotations

import pytest
from django.core.management import CommandError, call_command

from evalsite.studies.importing import read_manifest, stimuli_import
from evalsite.studies.models import Sentence, Stimulus

pytestmark = pytest.mark.django_db


@pytest.fixture
def clips(tmp_path, clip_library):
    for name, modality in [("a.mp4", "av"), ("b.mp4", "av"), ("a.wav", "audio")]:
        (tmp_path / name).write_bytes(clip_library.clip(modality, 0.2).read_bytes())
    return tmp_path


def manifest(directory, rows):
    path = directory / "manifest.csv"
    path.write_text("file,system,sentence,text,emotion,modality\n" + "\n".join(rows) + "\n")
    return path


def refusal(directory, rows) -> str:
    with pytest.raises(ValueError) as error:
        read_manifest(manifest(directory, rows))
    assert Stimulus.objects.count() == 0
    return str(error.value)


def test_the_documented_shape_a_new_sentences_text_on_its_first_row(clips, media_root):
    rows = ["a.mp4,other-group,s1,The first sentence.,happy,av", "a.wav,other-group,s1,,happy,audio"]
    stimuli_import(rows=read_manifest(manifest(clips, rows)))
    assert Stimulus.objects.count() == 2 and Sentence.objects.get(key="s1").text == "The first sentence."


def test_a_new_sentence_needs_its_text_on_its_first_row(clips):
    text = refusal(clips, ["a.wav,g,s1,,happy,audio", "a.mp4,g,s1,The first sentence.,happy,av"])
    assert "line 2: sentence 's1' is new: give its text" in text


def test_a_sentence_given_two_texts_is_refused(clips):
    text = refusal(clips, ["a.mp4,g,s1,One text.,happy,av", "a.wav,g,s1,Another text.,happy,audio"])
    assert "line 3: sentence 's1' has the text 'One text.' already" in text


def test_a_row_twice_in_the_manifest_is_refused(clips):
    text = refusal(clips, ["a.mp4,g,s1,Text.,happy,av", "b.mp4,g,s1,,happy,av"])
    assert "line 3: the same system, sentence, emotion and modality as line 2" in text


def test_a_row_already_stored_is_refused(clips, media_root):
    stimuli_import(rows=read_manifest(manifest(clips, ["a.mp4,g,s1,Text.,happy,av"])))
    with pytest.raises(ValueError, match="line 2: system 'g' has a stimulus for this sentence, emotion and modality"):
        read_manifest(manifest(clips, ["b.mp4,g,s1,,happy,av"]))
    assert Stimulus.objects.count() == 1


@pytest.mark.parametrize(
    ("system", "sentence", "named"),
    [
        ("<script>alert(1)</script>", "s1", "system '<script>"),
        ("Other Group", "s1", "system 'Other Group'"),
        ("g" * 51, "s1", "at most 50"),
        ("g", "../../etc", "sentence '../../etc'"),
        ("g", "a/b", "sentence 'a/b'"),
        ("g", "s" * 51, "sentence 'sss"),
    ],
)
def test_names_with_markup_slashes_or_too_long_are_refused(clips, system, sentence, named):
    text = refusal(clips, [f"a.mp4,{system},{sentence},Text.,happy,av"])
    assert named in text and "letters, digits" in text


def test_the_command_names_the_rows(clips):
    path = manifest(clips, ["a.mp4,<b>g</b>,s1,Text.,happy,av", "a.mp4,<b>g</b>,s1,,happy,av"])
    with pytest.raises(CommandError) as error:
        call_command("import_stimuli", str(path))
    assert error.value.returncode == 2
    assert "line 2: system '<b>g</b>'" in str(error.value) and "as line 2" in str(error.value)
    assert Stimulus.objects.count() == 0
