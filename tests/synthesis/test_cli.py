import subprocess
import sys
from pathlib import Path

from synthesis import cli

ROOT = Path(__file__).resolve().parents[2]


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "synthesis", *map(str, args)], cwd=ROOT, capture_output=True, text=True, timeout=300
    )


def test_help_lists_every_registered_command():
    result = run_cli("--help")
    assert result.returncode == 0
    for name in cli.COMMANDS:
        assert name in result.stdout


def test_unknown_command_is_one_line_and_exit_2():
    result = run_cli("fly-to-the-moon")
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1
    assert "fly-to-the-moon" in lines[0]
    assert "Traceback" not in result.stderr


def test_no_command_prints_help_and_exit_2():
    result = run_cli()
    assert result.returncode == 2
    assert "usage:" in result.stdout


def test_a_library_argument_error_is_told_with_the_commands_flag(tmp_path):
    import pytest

    from synthesis.errors import ArgumentError
    from synthesis.voice import train_voice

    # In the library, the message names the function's own parameter ...
    with pytest.raises(ArgumentError, match=r"^mdl_factor=0\.0 must be > 0$") as raised:
        train_voice(tmp_path / "corpus", tmp_path / "aam.npz", tmp_path / "voice", mdl_factor=0.0)
    assert raised.value.argument == "mdl_factor"
    # ... and on the command line the flag it came from: named otherwise (ARGUMENT_FLAGS) ...
    result = run_cli("train", tmp_path / "corpus", "--aam", tmp_path / "aam.npz", "-o", tmp_path / "v", "--mdl", "0")
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.strip().endswith("error: --mdl 0.0 must be > 0"), result.stderr
    # ... or of the same name as its destination.
    result = run_cli(
        "train", tmp_path / "corpus", "--aam", tmp_path / "aam.npz", "-o", tmp_path / "v", "--realign", "-1"
    )
    assert result.stderr.strip().endswith("error: --realign -1 must be >= 0"), result.stderr
    assert not (tmp_path / "v").exists()
