"""Chaos harness (issue 12): the running suite under load and faults, bounded in time, with counts.

    python tests/chaos_harness.py --profile short|full [--report docs/benchmarks/chaos]

Phases, all on 127.0.0.1 with the ACLM ROS environment (localhost discovery, private domain):

1. **suite under CPU load**: ``aclm_bringup`` (airspace, site selection, planner, bridge) with
   the bridge talking to the pymavlink test vehicle, while 2 busy processes load the CPU:
   - a late-joining monitor reads every node's latched ``*/state``;
   - a 100 Hz ``aircraft/state`` stream and a burst of emergencies (1000 in ``full``); counts
     plans published for an emergency after a newer emergency's plan (must be 0), checks that
     the latched plan is the newest emergency's, planner RSS before/after the burst;
   - hostile and 5 MB messages on every subscribed topic (the classes of
     ``hostile_payloads.py``); node deaths counted from the bring-up log;
   - ``kill -9`` of the planner and of the bridge at random moments; ``aclm_bringup`` restarts
     them; counts recoveries (a new pid ready on ``*/state``) and hand-offs after a bridge
     restart (the restarted bridge gets the latched plan and hands it off again);
2. **lossy MAVLink**: hand-offs to MAVSDK's MissionRawServer through the lossy UDP proxy, in
   both conditions of ``mavsdk_handoff_campaign.py``;
3. **demo landings under CPU load** (``full`` only): ``launch_scripts/aclm_demo`` end to end.

Deaths other than the killed ones, a plan for a superseded emergency, an erased complete
mission, or RSS growth >= 10 % after the burst are violations (``violations`` in the summary).
"""
from __future__ import annotations

import argparse
import json
import os
import random
import re
import signal
import socket
import subprocess
import sys
import threading
import time
import uuid
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))

from aclm_msgs_json.ros_env import apply_ros_env  # noqa: E402

apply_ros_env()

PROFILES = {
    "short": dict(burst=100, state_hz=100.0, burst_state_s=3.0, kills=1, lossy_runs=1, demos=0,
                  hostile_classes=("big_int_field", "surrogate_key", "deep_nesting", "oversized_5mb")),
    "full": dict(burst=1000, state_hz=100.0, burst_state_s=10.0, kills=3, lossy_runs=20, demos=3,
                 hostile_classes=None),
}
STATE = dict(lat_deg=38.84782705, lon_deg=-76.982213, alt_msl_m=2256.7, course_deg=1.5, airspeed_mps=46.3,
             wind={"speed_mps": 3.6, "from_deg": 290.0})
NODE_STATES = ("planner/state", "site_selection/state", "airspace/state", "handoff/state")


def _busy() -> list[subprocess.Popen]:
    return [subprocess.Popen([sys.executable, "-c", "while True: pass"]) for _ in range(2)]


def _stop(procs: list[subprocess.Popen]) -> None:
    for p in procs:
        if p.poll() is None:
            p.kill()
        p.wait()


def _rss_kb(pid: int) -> int:
    try:
        text = Path(f"/proc/{pid}/status").read_text()
    except OSError:
        return -1
    m = re.search(r"VmRSS:\s+(\d+)", text)
    return int(m.group(1)) if m else -1


def _free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Suite:
    """``aclm_bringup`` with the bridge on a pymavlink test vehicle, and a monitor node."""

    def __init__(self) -> None:
        from ros_testing import RosHarness, start_bringup

        from aclm_msgs_json.ros.qos import EMERGENCY_PUB_QOS, LATCHED_QOS, NODE_STATE_QOS, RELIABLE_QOS, STATE_QOS
        from aclm_planner.mavlink.link import local_port, open_link
        from aclm_planner.mavlink.vehicle import VehicleLink, VehicleMissionProtocol

        self.vehicle = VehicleMissionProtocol()
        vconn = open_link("udpin:127.0.0.1:0", source_system=1, source_component=1)
        self.vlink = VehicleLink(self.vehicle, vconn).start()
        self.ns = f"/aclm_chaos_{uuid.uuid4().hex[:6]}"
        self.proc, self.log = start_bringup(
            self.ns, "--set", f"mavlink_bridge_node.connection_url=udpout:127.0.0.1:{local_port(vconn)}",
            "--set", "mavlink_bridge_node.step_timeout_s=0.5", "--set", "planner_node.deadline_s=1.0")
        self.h = h = RosHarness()
        self.states: dict[str, dict] = {}
        for topic in NODE_STATES:
            h.probe.create_subscription(__import__("std_msgs.msg", fromlist=["String"]).String,
                                        f"{self.ns}/{topic}", lambda m, t=topic: self._on_state(t, m), NODE_STATE_QOS)
        self.plans = h.record(f"{self.ns}/plan", LATCHED_QOS, expect="landing_plan")
        self.status = h.record(f"{self.ns}/plan/status", RELIABLE_QOS, expect="plan_status")
        self.handoff = h.record(f"{self.ns}/handoff/status", RELIABLE_QOS, expect="handoff_status")
        self.epub = h.publisher(f"{self.ns}/emergency", EMERGENCY_PUB_QOS)
        self.spub = h.publisher(f"{self.ns}/aircraft/state", STATE_QOS)
        self.qos = {"aircraft/state": STATE_QOS, "emergency": EMERGENCY_PUB_QOS,
                    "airspace/cost_query": RELIABLE_QOS, "plan": LATCHED_QOS}

    def _on_state(self, topic: str, msg) -> None:
        from aclm_msgs_json import MessageError, decode

        try:
            self.states[topic] = decode(msg, expect="node_state")
        except MessageError:
            pass

    def ready(self, topic: str = "planner/state") -> bool:
        return bool(self.states.get(topic, {}).get("ready"))

    def pid(self, topic: str) -> int:
        return int(self.states.get(topic, {}).get("pid", -1))

    def deaths(self) -> list[str]:
        return [line.strip() for line in self.log if "exited with" in line]

    def emergency(self, eid: str) -> None:
        from aclm_msgs_json import encode, make

        now = time.time()
        self.epub.publish(encode(make("emergency", stamp_s=now, emergency_id=eid, kind="engine_out",
                                      state=dict(stamp_s=now, **STATE))))

    def state(self) -> None:
        from aclm_msgs_json import encode, make

        self.spub.publish(encode(make("aircraft_state", stamp_s=time.time(), source="chaos", **STATE)))

    def close(self) -> None:
        from ros_testing import stop_bringup

        self.h.close()
        stop_bringup(self.proc)
        self.vlink.stop()


#: how long the loaded suite may take to report every node ready, s: the numba warm-up of three nodes
#: under 2 busy processes took > 180 s at load average 11-14 (a shared machine); the wait is not a
#: requirement of the suite, the report gives the measured ``suite_ready_s``
SUITE_READY_TIMEOUT_S = 420.0


def suite_phase(cfg: dict, rng: random.Random) -> dict:
    from hostile_payloads import CLASSES, TOPICS, payloads
    from std_msgs.msg import String

    out: dict = {}
    busy = _busy()
    s = Suite()
    t0 = time.monotonic()
    try:
        assert s.h.spin_until(lambda: all(s.ready(t) for t in NODE_STATES), SUITE_READY_TIMEOUT_S), \
            f"suite not ready: {s.states}\n" + "".join(s.log[-40:])
        out["suite_ready_s"] = round(time.monotonic() - t0, 1)
        # -- a late-joining monitor reads every latched state
        from aclm_msgs_json.ros.qos import NODE_STATE_QOS

        late: dict[str, object] = {}
        for topic in NODE_STATES:
            s.h.probe.create_subscription(String, f"{s.ns}/{topic}", lambda m, t=topic: late.setdefault(t, m),
                                          NODE_STATE_QOS)
        s.h.spin_until(lambda: len(late) == len(NODE_STATES), 15)
        out["late_joiner_states_seen"] = f"{len(late)}/{len(NODE_STATES)}"
        # -- one emergency end to end (plan + hand-off to the test vehicle)
        s.emergency("chaos-first")
        got = s.h.spin_until(lambda: any(h["plan_id"] == "chaos-first.final" and h["step"] == "done"
                                         for h in s.handoff), 60)
        out["first_handoff_done"] = got
        # -- 100 Hz state stream + emergency burst. The RSS baseline is taken after a warm-up of
        # 20 superseded emergencies (first-use caches, thread arenas), so growth means a leak.
        for i in range(20):
            s.emergency(f"warmup-{i}")
        s.h.spin_until(lambda: any(p["emergency_id"] == "warmup-19" and not p["provisional"] for p in s.plans), 60)
        s.h.spin_for(2.0)
        planner_pid = s.pid("planner/state")
        rss_before = _rss_kb(planner_pid)
        stop_stream = threading.Event()
        sent_states = {"n": 0}

        def stream() -> None:
            period = 1.0 / cfg["state_hz"]
            nxt = time.monotonic()
            while not stop_stream.is_set():
                s.state()
                sent_states["n"] += 1
                nxt += period
                time.sleep(max(0.0, nxt - time.monotonic()))

        streamer = threading.Thread(target=stream, daemon=True)
        streamer.start()
        n_plans_before = len(s.plans)
        ids = [f"burst-{i}" for i in range(cfg["burst"])]
        t_burst = time.monotonic()
        for eid in ids:
            s.emergency(eid)
            s.h.executor.spin_once(timeout_sec=0)
        out["burst_publish_s"] = round(time.monotonic() - t_burst, 2)
        last = ids[-1]
        s.h.spin_until(lambda: any(p["emergency_id"] == last and not p["provisional"] for p in s.plans), 90)
        s.h.spin_for(cfg["burst_state_s"])
        stop_stream.set()
        streamer.join()
        s.h.spin_for(3.0)
        rss_after = _rss_kb(planner_pid)
        order = {eid: i for i, eid in enumerate(ids)}
        burst_plans = [p for p in s.plans[n_plans_before:] if p["emergency_id"] in order]
        stale_after_newer, newest = 0, -1
        for p in burst_plans:
            k = order[p["emergency_id"]]
            if k < newest:
                stale_after_newer += 1
            newest = max(newest, k)
        out.update(burst_emergencies=len(ids), states_streamed=sent_states["n"], burst_plans_received=len(burst_plans),
                   plans_for_superseded_after_newer=stale_after_newer,
                   latched_plan_is_newest=bool(s.plans) and s.plans[-1]["emergency_id"] == last,
                   newest_final_plan=any(p["emergency_id"] == last and not p["provisional"] for p in s.plans),
                   planner_rss_kb_before=rss_before, planner_rss_kb_after=rss_after,
                   planner_rss_growth=round((rss_after - rss_before) / rss_before, 3) if rss_before > 0 else None)
        # -- hostile and 5 MB messages on every subscribed topic
        classes = cfg["hostile_classes"] or CLASSES
        n_hostile = 0
        for topic, name in TOPICS.items():
            pub = s.h.publisher(f"{s.ns}/{topic}", s.qos[topic])
            for cls in classes:
                pub.publish(String(data=payloads(name)[cls]))
                n_hostile += 1
                s.h.spin_for(0.05)
        for junk in ("", "{", "[]", "null", '{"schema": 5}'):
            for topic in TOPICS:
                s.h.publisher(f"{s.ns}/{topic}", s.qos[topic]).publish(String(data=junk))
                n_hostile += 1
        s.h.spin_for(3.0)
        out["hostile_messages"] = n_hostile
        out["deaths_before_kills"] = len(s.deaths())
        s.emergency("chaos-after-hostile")
        out["plans_after_hostile"] = s.h.spin_until(
            lambda: any(p["emergency_id"] == "chaos-after-hostile" and not p["provisional"] for p in s.plans), 60)
        # -- kill -9 planner and bridge at random moments; bring-up restarts them
        recoveries, recover_s, handoffs_after_bridge_restart, replanned_after_restart = 0, [], 0, 0
        kills = 0
        stop_stream.clear()  # the aircraft keeps reporting its state (10 Hz) while nodes die
        def slow_stream() -> None:
            while not stop_stream.is_set():
                s.state()
                time.sleep(0.1)

        streamer = threading.Thread(target=slow_stream, daemon=True)
        streamer.start()
        for k in range(cfg["kills"]):
            for topic in ("planner/state", "handoff/state"):
                old = s.pid(topic)
                if topic == "planner/state":  # kill mid-plan
                    s.emergency(f"chaos-kill-{k}")
                    time.sleep(rng.uniform(0.0, 0.5))
                else:  # kill the bridge at a random moment after a final plan is latched
                    eid = f"chaos-prebridge-{k}"
                    s.emergency(eid)
                    s.h.spin_until(lambda e=eid: any(p["emergency_id"] == e and not p["provisional"]
                                                     for p in s.plans), 60)
                    time.sleep(rng.uniform(0.0, 1.0))
                os.kill(old, signal.SIGKILL)
                kills += 1
                t_kill = time.monotonic()
                ok = s.h.spin_until(lambda t=topic, o=old: s.pid(t) not in (old, -1) and s.ready(t), 120)
                if ok:
                    recoveries += 1
                    recover_s.append(round(time.monotonic() - t_kill, 1))
                if topic == "planner/state" and ok:
                    # the restarted planner receives the latched emergency and plans it
                    if s.h.spin_until(lambda k=k: any(p["emergency_id"] == f"chaos-kill-{k}" and not p["provisional"]
                                                      for p in s.plans), 60):
                        replanned_after_restart += 1
                if topic == "handoff/state" and ok:
                    # The restarted bridge receives the latched plan and hands it off again. Its
                    # volatile handoff/status can precede this monitor's discovery of the new
                    # process, so the outcome is read from the latched handoff/state.
                    def handed_off(t=topic, o=old) -> bool:
                        st = s.states.get(t, {})
                        return st.get("pid") not in (o, None) and bool(st.get("info", {}).get("last_ok"))

                    if s.h.spin_until(handed_off, 60):
                        handoffs_after_bridge_restart += 1
        s.emergency("chaos-after-kills")
        out["plans_after_kills"] = s.h.spin_until(
            lambda: any(p["emergency_id"] == "chaos-after-kills" and not p["provisional"] for p in s.plans), 90)
        stop_stream.set()
        streamer.join()
        out.update(kills=kills, recoveries=recoveries, recovery_s=recover_s,
                   emergencies_planned_after_planner_restart=replanned_after_restart,
                   handoffs_after_bridge_restart=handoffs_after_bridge_restart,
                   node_deaths=len(s.deaths()), unexpected_deaths=len(s.deaths()) - kills,
                   suite_alive=s.proc.poll() is None)
    finally:
        s.close()
        _stop(busy)
    out["duration_s"] = round(time.monotonic() - t0, 1)
    return out


def lossy_phase(cfg: dict) -> dict:
    from dataclasses import asdict

    from mavsdk_handoff_campaign import CONFIG, campaign

    t0 = time.monotonic()
    out = campaign(cfg["lossy_runs"])
    for summary in out.values():
        summary["results"] = [{k: r[k] for k in ("ok", "step", "result", "vehicle_mission", "duration_s",
                                                  "vehicle_received_all", "clears_sent", "erased_complete")}
                              | ({} if r["ok"] else {"detail": r["detail"][:300]}) for r in summary["results"]]
    return {"conditions": out, "duration_s": round(time.monotonic() - t0, 1), "handoff_config": asdict(CONFIG)}


def demo_phase(cfg: dict) -> dict:
    landed, runs = 0, []
    t0 = time.monotonic()
    busy = _busy()
    try:
        for i in range(cfg["demos"]):
            env = dict(os.environ)
            out = subprocess.run([sys.executable, str(REPO / "launch_scripts" / "aclm_demo"), "--out",
                                  str(REPO / "out" / "chaos" / f"demo{i}")], capture_output=True, text=True,
                                 timeout=600, env=env)
            lines = out.stdout.strip().splitlines()
            try:
                result = json.loads(lines[-1])
            except (IndexError, ValueError):
                result = {"reached_threshold": False, "failures": [out.stdout[-500:]]}
            landed += bool(result.get("reached_threshold"))
            runs.append({"reached_threshold": result.get("reached_threshold"), "handoff_done": result.get(
                "handoff_done"), "failures": result.get("failures")})
    finally:
        _stop(busy)
    return {"runs": len(runs), "landed": landed, "results": runs, "duration_s": round(time.monotonic() - t0, 1)}


def violations(report: dict) -> list[str]:
    v = []
    s = report.get("suite", {})
    if s.get("unexpected_deaths", 0) != 0:
        v.append(f"{s['unexpected_deaths']} node deaths besides the {s.get('kills')} kills")
    if s.get("plans_for_superseded_after_newer", 0) != 0:
        v.append("a plan for a superseded emergency was published after a newer one")
    if not s.get("latched_plan_is_newest", True) or not s.get("newest_final_plan", True):
        v.append("the latched plan is not the newest emergency's")
    growth = s.get("planner_rss_growth")
    if growth is not None and growth >= 0.10:
        v.append(f"planner RSS grew {growth:.0%} after the burst")
    if s.get("kills") and s.get("handoffs_after_bridge_restart") != s.get("kills") // 2:
        v.append(f"{s.get('handoffs_after_bridge_restart')} hand-offs after {s.get('kills') // 2} bridge restarts")
    if s.get("recoveries") != s.get("kills"):
        v.append(f"{s.get('recoveries')} of {s.get('kills')} killed nodes came back ready")
    if s.get("late_joiner_states_seen") not in (None, f"{len(NODE_STATES)}/{len(NODE_STATES)}"):
        v.append(f"late joiner saw {s.get('late_joiner_states_seen')} node states")
    for name, c in report.get("lossy", {}).get("conditions", {}).items():
        if c["erased_complete"]:
            v.append(f"{name}: {c['erased_complete']} complete missions erased")
    return v


def write_report(report: dict, directory: Path) -> None:
    directory.mkdir(parents=True, exist_ok=True)
    (directory / "summary.json").write_text(json.dumps(report, indent=1))
    s, lossy, demo = report.get("suite", {}), report.get("lossy", {}), report.get("demo", {})
    phases = ", ".join(report.get("phases", ["suite", "lossy", "demo"]))
    lines = [f"# Chaos harness report ({report['profile']} profile)", "",
             f"Run {report['started_utc']} at commit {report.get('commit', 'unknown')} on {os.cpu_count()} cores "
             f"(phases: {phases}), {report['duration_s']:.0f} s in all. "
             "Produced by `scripts/chaos.sh` (`tests/chaos_harness.py`); every number below is counted by the "
             "harness, none is typed in. Violations: " + ("none" if not report["violations"] else
                                                          "; ".join(report["violations"])), ""]
    if s:
        lines += ["## Suite under CPU load (2 busy processes)", "", "| count | value |", "|---|---|"]
    for key in ("suite_ready_s", "late_joiner_states_seen", "first_handoff_done", "burst_emergencies",
                "states_streamed", "burst_publish_s", "burst_plans_received", "plans_for_superseded_after_newer",
                "latched_plan_is_newest", "newest_final_plan", "planner_rss_kb_before", "planner_rss_kb_after",
                "planner_rss_growth", "hostile_messages", "deaths_before_kills", "plans_after_hostile", "kills",
                "recoveries", "recovery_s", "emergencies_planned_after_planner_restart",
                "handoffs_after_bridge_restart", "plans_after_kills", "node_deaths",
                "unexpected_deaths", "suite_alive", "duration_s"):
        if key in s:
            lines.append(f"| {key} | {s[key]} |")
    if lossy:
        hc = lossy.get("handoff_config", {})
        settings = ", ".join(f"{k} {hc[k]}" for k in ("step_timeout_s", "retries", "command_timeout_s",
                                                      "command_retries", "upload_attempts", "verify_deadline_s")
                             if k in hc)
        lines += ["", "## MAVLink hand-offs to MAVSDK MissionRawServer through the lossy proxy", "",
                  f"52-item mission; hand-off settings: {settings or 'not recorded'}. MAVSDK has no AUTO, so "
                  "DONE = accepted (or verified by read-back) and item 1 current. A vehicle 'holds the mission' "
                  "when MAVSDK reported an incoming mission equal to the one sent, item by item.", "",
                  "| condition | runs | complete | clean failures | complete missions erased | duration min / "
                  "median / max (s, complete runs) |", "|---|---|---|---|---|---|"]
        for name, c in lossy["conditions"].items():
            lines.append(f"| {name} | {c['runs']} | {c['complete']} ({c['complete_rate']:.0%}) | "
                         f"{c['clean_failures']} | {c['erased_complete']} | {c['duration_s_min']} / "
                         f"{c['duration_s_median']} / {c['duration_s_max']} |")
        lines += ["", "Failures by what the vehicle was left holding:", ""]
        for name, c in lossy["conditions"].items():
            held: dict[str, int] = {}
            for r in c["results"]:
                if not r["ok"]:
                    held[r["vehicle_mission"]] = held.get(r["vehicle_mission"], 0) + 1
            exact = sum(1 for r in c["results"] if r["vehicle_received_all"])
            lines.append(f"- {name}: {held or 'no failures'}; the vehicle held the mission in {exact} of "
                         f"{c['runs']} runs")
            lines += [f"  - run {i}: {r['vehicle_mission']}: {r['detail']}" for i, r in enumerate(c["results"])
                      if not r["ok"] and r.get("detail")]
    if demo:
        lines += ["", "## Demo landings under CPU load", "", f"{demo['landed']} of {demo['runs']} demo runs reached "
                  f"the runway threshold ({demo['duration_s']:.0f} s)."]
    (directory / "report.md").write_text("\n".join(lines) + "\n")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", choices=sorted(PROFILES), default="short")
    ap.add_argument("--report", type=Path, default=None, help="directory for report.md and summary.json")
    ap.add_argument("--phases", default="suite,lossy,demo")
    ap.add_argument("--demos", type=int, default=None, help="demo runs under load (overrides the profile)")
    ap.add_argument("--lossy-runs", type=int, default=None, help="hand-offs per condition (overrides the profile)")
    args = ap.parse_args(argv)
    cfg = dict(PROFILES[args.profile])
    if args.demos is not None:
        cfg["demos"] = args.demos
    if args.lossy_runs is not None:
        cfg["lossy_runs"] = args.lossy_runs
    rng = random.Random(12)
    t0 = time.monotonic()
    report: dict = {"profile": args.profile, "config": {k: v for k, v in cfg.items() if k != "hostile_classes"},
                    "started_utc": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime())}
    phases = args.phases.split(",")
    report["phases"] = phases
    report["commit"] = subprocess.run(["git", "-C", str(REPO), "rev-parse", "--short", "HEAD"], capture_output=True,
                                      text=True).stdout.strip() or "unknown"
    lossy_result: dict = {}
    lossy_thread = None
    if "lossy" in phases:  # mostly waiting on timeouts: runs beside the suite phase
        lossy_thread = threading.Thread(target=lambda: lossy_result.update(lossy_phase(cfg)), daemon=True)
        lossy_thread.start()
    if "suite" in phases:
        report["suite"] = suite_phase(cfg, rng)
    if "demo" in phases and cfg["demos"]:
        report["demo"] = demo_phase(cfg)
    if lossy_thread is not None:
        lossy_thread.join()
        report["lossy"] = lossy_result
    report["duration_s"] = round(time.monotonic() - t0, 1)
    report["violations"] = violations(report)
    if args.report is not None:
        write_report(report, args.report)
    print(json.dumps({k: v for k, v in report.items() if k != "lossy"}, indent=1))
    if "lossy" in report:
        print(json.dumps({n: {k: v for k, v in c.items() if k != "results"}
                          for n, c in report["lossy"]["conditions"].items()}, indent=1))
    return 1 if report["violations"] else 0


if __name__ == "__main__":
    sys.exit(main())
