"""One retrying loop for every MAVLink exchange (issue 14): same timing, same counters, same ending.

Each exchange faces a silent vehicle: it sends its message, re-sends it every ``timeout_s``
exactly ``retries`` times (``retries_used``/``resends`` count them, whatever the exchange), then
ends with ``TIMEOUT``.
"""
from __future__ import annotations

import pytest
from test_mavlink_mission import make_plan

from aclm_planner.mavlink.download import MissionDownload
from aclm_planner.mavlink.heartbeat import WaitHeartbeat
from aclm_planner.mavlink.mission import plan_to_mission
from aclm_planner.mavlink.mode import CommandLong, SetMissionCurrent
from aclm_planner.mavlink.protocol import MAVLINK as M
from aclm_planner.mavlink.protocol import RetryingExchange
from aclm_planner.mavlink.upload import MissionClear, MissionUpload

EXCHANGES = {
    "heartbeat": lambda: WaitHeartbeat(timeout_s=0.4, retries=3),
    "command_long": lambda: CommandLong(1, 1, M.MAV_CMD_DO_SET_MODE, (1, 10), timeout_s=0.4, retries=3),
    "clear": lambda: MissionClear(1, 1, step_timeout_s=0.4, retries=3),
    "upload_count": lambda: MissionUpload(plan_to_mission(make_plan()), 1, 1, step_timeout_s=0.4, retries=3),
}


def _silent(ex: RetryingExchange, t_max: float = 30.0, dt: float = 0.01):
    sent = [(0.0, m) for m in ex.start(0.0)]
    t = 0.0
    while not ex.finished and t < t_max:
        t = round(t + dt, 6)
        sent += [(t, m) for m in ex.on_tick(t)]
    return sent, t


@pytest.mark.parametrize("name", sorted(EXCHANGES))
def test_retry_loop__silent_vehicle_gets_retries_plus_one_sends_then_timeout(name):
    ex = EXCHANGES[name]()
    assert isinstance(ex, RetryingExchange)
    sent, t = _silent(ex)
    times = [ts for ts, _ in sent]
    assert times == pytest.approx([0.0, 0.4, 0.8, 1.2], abs=0.015), times
    assert len({m.get_type() for _, m in sent}) == 1
    assert ex.finished and not ex.ok and ex.result == "TIMEOUT"
    assert ex.resends == ex.retries_used == 3 and t == pytest.approx(1.6, abs=0.03)


def test_retry_loop__command_confirmation_counts_the_re_sends():
    ex = CommandLong(1, 1, M.MAV_CMD_DO_SET_MODE, (1, 10), timeout_s=0.4, retries=3)
    sent, _ = _silent(ex)
    assert [m.confirmation for _, m in sent] == [0, 1, 2, 3]


def test_retry_loop__fallback_runs_its_own_retries_after_the_command_times_out():
    ex = SetMissionCurrent(1, 1, 1, timeout_s=0.4, retries=1)
    sent, t = _silent(ex)
    assert [m.get_type() for _, m in sent] == ["COMMAND_LONG"] * 2 + ["MISSION_SET_CURRENT"] * 2
    assert ex.result == "TIMEOUT" and t == pytest.approx(1.6, abs=0.03)


def test_retry_loop__read_back_restarts_instead_of_ending_until_its_deadline():
    ex = MissionDownload(1, 1, request_interval_s=0.25, retries=2, restart_wait_s=0.5, deadline_s=5.0)
    sent, t = _silent(ex)
    kinds = [m.get_type() for _, m in sent]
    assert set(kinds) == {"MISSION_REQUEST_LIST"} and ex.restarts_used >= 3
    assert ex.result == "TIMEOUT" and t == pytest.approx(5.0, abs=0.03)
