"""ArduPlane SITL (../shared/ardupilot) speaks ArduPilot MAVLink 2 and honours per-link rate requests.

``tests/sitl_cases/ardupilot_basic.py`` runs inside a private network namespace (the SITL
listens on 0.0.0.0) and reports one JSON line; see its docstring for what it measures. Rates
are counted over 5 s at speedup 1, so +-1 message (0.2 Hz) is counting error; a requested
rate counts as honoured within 20 %.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest

from aclm_planner.sitl.ardupilot import sitl_binary
from aclm_planner.sitl.private_net import private_net_available, private_net_script, run_in_private_net

CASE = Path(__file__).resolve().parent / "sitl_cases" / "ardupilot_basic.py"
HONOURED_REL = 0.2



@pytest.fixture(scope="module")
def basic() -> dict:
    if not private_net_available():
        pytest.skip(f"needs root and {private_net_script()} for a private network namespace")
    if not sitl_binary().is_file():
        pytest.skip(f"ArduPlane SITL not found at {sitl_binary()}")
    proc = run_in_private_net([sys.executable, str(CASE)], timeout_s=180.0)
    assert proc.returncode == 0, f"case failed ({proc.returncode}):\n{proc.stdout[-3000:]}\n{proc.stderr[-3000:]}"
    return json.loads(proc.stdout.strip().splitlines()[-1])


@pytest.mark.slow
def test_heartbeat_is_ardupilotmega_fixed_wing_mavlink2(basic):
    hb = basic["heartbeat"]
    assert hb["autopilot"] == 3 and hb["autopilot_serial1"] == 3  # MAV_AUTOPILOT_ARDUPILOTMEGA
    assert hb["type"] == 1  # MAV_TYPE_FIXED_WING
    assert hb["wire_protocol"] == 2


@pytest.mark.slow
def test_both_links_stream_by_default(basic):
    for link in ("serial0", "serial1"):
        rates = basic["default_hz"][link]
        assert all(0.5 <= hz <= 2.0 for hz in rates.values()), (link, rates)


@pytest.mark.slow
def test_set_message_interval_is_acked_and_honoured_on_its_link_only(basic):
    assert set(basic["set_message_interval_ack"].values()) == {"MAV_RESULT_ACCEPTED"}
    for name, want in basic["requested_hz"].items():
        assert basic["after_interval_hz"]["serial1"][name] == pytest.approx(want, rel=HONOURED_REL), name
        assert basic["after_interval_hz"]["serial0"][name] <= 2.0, name  # other link unchanged


@pytest.mark.slow
def test_request_data_stream_sets_the_rate_of_its_link(basic):
    rds = basic["request_data_stream"]
    assert rds["attitude_hz_serial0"] == pytest.approx(rds["hz"], rel=HONOURED_REL)
    # the SET_MESSAGE_INTERVAL of the other link still holds
    assert rds["attitude_hz_serial1"] == pytest.approx(basic["requested_hz"]["ATTITUDE"], rel=HONOURED_REL)


def test_harness_refuses_to_start_outside_the_namespace():
    from aclm_planner.sitl.ardupilot import ArduPlaneSitl, SitlError
    from aclm_planner.sitl.private_net import in_private_net

    if in_private_net():
        pytest.skip("already inside a private namespace")
    with pytest.raises(SitlError, match="private network namespace"):
        with ArduPlaneSitl(home=(0.0, 0.0, 0.0, 0.0)):
            pass
