"""ruff finds nothing in the repository: the lint gate of ``make lint`` runs in ``make test`` (and so in CI) too.

The configuration is ``[tool.ruff]`` in pyproject.toml; the files are the ones ruff finds from the
repository root (the packages, scripts, tests and launch scripts), as ``make lint`` checks them.
"""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def test_ruff_reports_nothing_in_the_repository():
    ruff = Path(sys.executable).with_name("ruff")
    cmd = [str(ruff)] if ruff.exists() else [sys.executable, "-m", "ruff"]
    proc = subprocess.run([*cmd, "check", "--no-cache", "."], cwd=REPO, capture_output=True, text=True,
                          timeout=300, check=False)
    assert proc.returncode == 0, f"ruff found problems:\n{proc.stdout[-6000:]}\n{proc.stderr[-2000:]}"
