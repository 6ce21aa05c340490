"""``synthesis`` is an embedded package: it imports, and its CLI runs, where Django cannot be imported."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# A meta-path hook that makes every import of django fail, as on a machine without it.
NO_DJANGO = """
import importlib.abc, pkgutil, sys
class _NoDjango(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name == "django" or name.startswith("django."):
            raise ModuleNotFoundError(f"No module named {name!r} (blocked by the test)")
        return None
sys.meta_path.insert(0, _NoDjango())
"""


def run_python(code: str) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-c", NO_DJANGO + code],
        cwd=ROOT,
        capture_output=True,
        text=True,
        timeout=120,
        env={**os.environ, "PYTHONPATH": str(ROOT)},
    )


def test_django_is_really_blocked():
    result = run_python("import django")
    assert result.returncode != 0
    assert "blocked by the test" in result.stderr


@pytest.mark.slow
def test_every_synthesis_module_imports_without_django():
    result = run_python(
        "import synthesis, pkgutil, importlib\n"
        "names = [m.name for m in pkgutil.walk_packages(synthesis.__path__, 'synthesis.')\n"
        "         if not m.name.endswith('__main__')]\n"
        "for name in names: importlib.import_module(name)\n"
        "print(len(names), 'modules'); assert 'django' not in sys.modules\n"
    )
    assert result.returncode == 0, result.stderr
    assert "modules" in result.stdout


def test_cli_help_runs_without_django():
    result = run_python(
        "import runpy, sys; sys.argv = ['synthesis', '--help']; runpy.run_module('synthesis', run_name='__main__')"
    )
    assert "usage: python -m synthesis" in result.stdout, result.stderr


def test_no_synthesis_source_mentions_django_imports():
    offenders = [
        str(p)
        for p in (ROOT / "synthesis").rglob("*.py")
        if "import django" in p.read_text() or "from django" in p.read_text()
    ]
    assert offenders == []
