"""``python -m synthesis record-corpus`` as a user runs it."""

import hashlib
import os

import cv2
import pytest

from tests.synthesis.cli_helpers import assert_usage_error, run_cli


def run(*args):
    return run_cli("record-corpus", *args, timeout=600)


@pytest.mark.slow
def test_records_a_corpus_with_preview_and_is_deterministic(tmp_path):
    first = run(tmp_path / "a", "--sentences-per-emotion", 1, "--size", 96, "--seed", 5, "--preview")
    assert first.returncode == 0, first.stderr
    assert "wrote" in first.stdout and "8 clips" in first.stdout
    assert "frame" in first.stderr  # the progress bar
    preview = cv2.imread(str(tmp_path / "a" / "preview.png"))
    assert preview.shape == (8 * 150, 6 * 150, 3)
    second = run(tmp_path / "b", "--sentences-per-emotion", 1, "--size", 96, "--seed", 5)
    assert second.returncode == 0

    def digest(root):
        return {
            p.relative_to(root).as_posix(): hashlib.sha256(p.read_bytes()).hexdigest()
            for p in root.rglob("*")
            if p.is_file() and p.name != "preview.png"
        }

    assert digest(tmp_path / "a") == digest(tmp_path / "b")


def test_existing_output_is_refused_with_nothing_written(tmp_path):
    out = tmp_path / "taken"
    out.mkdir()
    (out / "notes.txt").write_text("mine")
    result = run(out, "--sentences-per-emotion", 1)
    assert_usage_error(result, str(out), "not empty")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["taken"]
    assert [p.name for p in out.iterdir()] == ["notes.txt"]


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (["--sentences-per-emotion", "0"], "--sentences-per-emotion 0"),
        (["--sentences-per-emotion", "1", "--size", "63"], "--size 63"),
        (["--sentences-per-emotion", "1", "--fps", "0"], "--fps 0"),
        (["--sentences-per-emotion", "ten"], "'ten'"),
        ([], "--sentences-per-emotion"),
    ],
)
def test_bad_arguments_are_one_line_errors(tmp_path, args, fragment):
    result = run(tmp_path / "out", *args)
    assert_usage_error(result, fragment)
    assert list(tmp_path.iterdir()) == []


def test_missing_parent_directory_is_a_clear_error(tmp_path):
    result = run(tmp_path / "no" / "such" / "dir", "--sentences-per-emotion", 1)
    assert_usage_error(result, "does not exist")


@pytest.mark.skipif(os.geteuid() == 0, reason="root can write to read-only directories")
def test_unwritable_parent_is_a_clear_error(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir(mode=0o500)
    result = run(locked / "out", "--sentences-per-emotion", 1)
    assert_usage_error(result, "Permission denied")


def test_parent_that_is_a_file_is_a_clear_error(tmp_path):
    blocker = tmp_path / "file.txt"
    blocker.write_text("not a directory")
    result = run(blocker / "out", "--sentences-per-emotion", 1)
    assert_usage_error(result, "file.txt")
    assert blocker.read_text() == "not a directory"


def test_without_festival_the_command_says_how_to_install_it(tmp_path):
    """A machine without Debian's festival: one line with the apt-get command and the way round it,
    and nothing written."""
    result = run_cli("record-corpus", tmp_path / "out", "--sentences-per-emotion", 1, env={"PATH": str(tmp_path)})
    assert_usage_error(result, "apt-get install festival festvox-us-slt-hts")
    assert list(tmp_path.iterdir()) == []
