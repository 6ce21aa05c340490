"""menpofit, the AAM peer of the benchmarks: its own venv under var/peers/menpofit (numpy < 2),
installed on first use, and the way its side scripts in benchmarks/peers/ are run."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

from machine import SINGLE_THREAD

ROOT = Path(__file__).resolve().parents[1]
PEER_VENV = ROOT / "var" / "peers" / "menpofit"


def ensure_peer() -> Path:
    """The peer venv's python, creating the venv first if needed."""
    python = PEER_VENV / "bin" / "python"
    if not python.exists():
        subprocess.run([sys.executable, "-m", "venv", str(PEER_VENV)], check=True)
        subprocess.run(
            [str(python), "-m", "pip", "install", "-q", "menpo", "menpofit", "numpy<2", "scipy<1.14"],
            check=True,
        )
    return python


def run_peer(script: str, *args) -> dict | None:
    """Run ``benchmarks/peers/SCRIPT`` in the peer venv with one BLAS thread; the JSON its last
    line prints, or None (with its error shown) when it fails."""
    result = subprocess.run(
        [str(ensure_peer()), str(Path(__file__).parent / "peers" / script), *map(str, args)],
        capture_output=True,
        text=True,
        env={**os.environ, **SINGLE_THREAD},
    )
    if result.returncode != 0:
        print("menpofit failed:", result.stderr[-2000:])
        return None
    return json.loads(result.stdout.strip().splitlines()[-1])
