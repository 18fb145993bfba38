"""Short chaos run (``make test``): the suite under CPU load, a burst, hostile input, kill -9 and
restarts, a late joiner and lossy MAVLink hand-offs; no violation allowed. The full campaign
(1000-emergency burst, 20 lossy hand-offs per condition, demos under load) is
``scripts/chaos.sh``, which writes docs/benchmarks/chaos/."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.chaos, pytest.mark.slow, pytest.mark.ros]
HERE = Path(__file__).resolve().parent


def test_short_chaos_run_has_no_violation(tmp_path):
    out = subprocess.run([sys.executable, str(HERE / "chaos_harness.py"), "--profile", "short", "--report",
                          str(tmp_path)], capture_output=True, text=True, timeout=420)
    summary = json.loads((tmp_path / "summary.json").read_text())
    assert summary["violations"] == [], summary["violations"]
    assert out.returncode == 0, out.stdout[-3000:] + out.stderr[-3000:]
    suite = summary["suite"]
    assert suite["kills"] == suite["recoveries"] == 2 and suite["unexpected_deaths"] == 0
    assert suite["late_joiner_states_seen"] == "4/4" and suite["plans_for_superseded_after_newer"] == 0
    assert suite["handoffs_after_bridge_restart"] == 1
    # Reported, not required: a restarted planner plans the latched emergency only if a fresh
    # aircraft/state reached it first; otherwise it refuses it as STALE_STATE (by design).
    assert suite["emergencies_planned_after_planner_restart"] in (0, 1)
    for cond in summary["lossy"]["conditions"].values():
        assert cond["erased_complete"] == 0
