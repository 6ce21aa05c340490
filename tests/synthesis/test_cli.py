import subprocess
import sys
from pathlib import Path

from synthesis import cli

ROOT = Path(__file__).resolve().parents[2]


def run_cli(*args: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "synthesis", *args], cwd=ROOT, capture_output=True, text=True, timeout=300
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
