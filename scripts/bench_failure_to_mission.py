#!/usr/bin/env python3
"""Benchmark: from the engine failure to the contingency mission accepted by the vehicle, over MAVLink.

The whole chain on one ROS graph, as ``make demo`` runs it: the suite (``aclm_bringup``: airspace,
site selection, planner, mavlink_bridge_node) runs once; for each case a new ``c182_sim_node``
(JSBSim, MAVLink only, ``--autopilot`` dialect) cruises from a random state over the dc scenario and
its engine fails at a random time. Measured per case, on the simulator's clock (it runs at 1x from
the failure until AUTO, so these are real-time seconds):

- detection: ACLM's ``emergency`` (its evidence's ``detected_vehicle_time_s``) minus the failure;
- accepted: the vehicle's ``mission_received`` (the simulator accepted the upload) minus the failure;
- AUTO: the simulator's ``auto_engaged`` minus the failure.

A case that is not detected, planned or accepted within ``--case-timeout-s`` is reported by name
with what the planner and the bridge said. Usage::

    python scripts/bench_failure_to_mission.py --cases 20 --autopilot ardupilot --out docs/benchmarks/vehicle
"""
from __future__ import annotations

import argparse
import json
import os
import random
import signal
import socket
import statistics
import subprocess
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "launch_scripts"))
from _venv import ensure_venv  # noqa: E402

ensure_venv()

import rclpy  # noqa: E402
from rclpy.node import Node  # noqa: E402
from std_msgs.msg import String  # noqa: E402
from tqdm import tqdm  # noqa: E402

from aclm_msgs_json import MessageError, decode  # noqa: E402
from aclm_msgs_json.ros.qos import EMERGENCY_SUB_QOS, NODE_STATE_QOS, RELIABLE_QOS  # noqa: E402
from aclm_msgs_json.ros_run import package_share, resolve_executable, workspace_env  # noqa: E402

NAMESPACE = "/aclm_bench"
#: the dc scenario's cruise box, clear of P-56 (an engine failure inside it gets no plan today: issue 26)
LAT_RANGE, LON_RANGE = (38.80, 38.98), (-77.20, -76.90)
P56 = (38.8895, -77.0353, 0.03)  # centre and a clearance radius in degrees


def free_udp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_DGRAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def draw_case(rng: random.Random, k: int) -> dict:
    while True:
        lat, lon = rng.uniform(*LAT_RANGE), rng.uniform(*LON_RANGE)
        if (lat - P56[0]) ** 2 + (lon - P56[1]) ** 2 > P56[2] ** 2:
            break
    return {"case": k, "initial_lat_deg": round(lat, 5), "initial_lon_deg": round(lon, 5),
            "initial_alt_ft": float(round(rng.uniform(4000.0, 8000.0))),
            "initial_heading_deg": round(rng.uniform(0.0, 359.0), 1),
            "initial_airspeed_kt": float(round(rng.uniform(90.0, 110.0))),
            "engine_fail_at_s": round(rng.uniform(20.0, 60.0), 1),
            "wind_speed_kt": float(round(rng.uniform(0.0, 15.0))),
            "wind_from_deg": float(round(rng.uniform(0.0, 359.0)))}


class Recorder(Node):
    def __init__(self) -> None:
        super().__init__("bench_failure_to_mission", namespace=NAMESPACE)
        self.events: list[dict] = []
        self.emergencies: list[dict] = []
        self.statuses: list[dict] = []
        self.ready = False
        self.create_subscription(String, "sim/event", lambda m: self._add(m, "sim_event", self.events), RELIABLE_QOS)
        self.create_subscription(String, "emergency", lambda m: self._add(m, "emergency", self.emergencies),
                                 EMERGENCY_SUB_QOS)
        self.create_subscription(String, "plan/status", lambda m: self._add(m, "plan_status", self.statuses),
                                 RELIABLE_QOS)
        self.create_subscription(String, "planner/state", self._on_state, NODE_STATE_QOS)

    def _add(self, msg: String, schema: str, into: list) -> None:
        try:
            into.append(decode(msg, expect=schema))
        except MessageError:
            pass

    def _on_state(self, msg: String) -> None:
        try:
            self.ready = self.ready or bool(decode(msg, expect="node_state")["ready"])
        except MessageError:
            pass

    def event(self, name: str) -> dict | None:
        return next((e for e in self.events if e["event"] == name), None)

    def clear(self) -> None:
        self.events.clear()
        self.emergencies.clear()
        self.statuses.clear()


def spin_until(node: Node, cond, timeout_s: float) -> bool:
    deadline = time.monotonic() + timeout_s
    while not cond() and time.monotonic() < deadline:
        rclpy.spin_once(node, timeout_sec=0.05)
    return bool(cond())


def run_case(rec: Recorder, case: dict, port: int, autopilot: str, env: dict, timeout_s: float, log: Path) -> dict:
    exe = resolve_executable("aclm_planner", "c182_sim_node", env)
    params = package_share("aclm_planner", env) / "config" / "c182_sim.yaml"
    overrides = {**{k: v for k, v in case.items() if k != "case"}, "mavlink_url": f"udpin:127.0.0.1:{port}",
                 "autopilot": autopilot, "track_file": "''", "max_sim_time_s": 600.0, "time_scale": 10.0}
    cmd = [str(exe), "--ros-args", "-r", f"__ns:={NAMESPACE}", "--params-file", str(params)]
    for k, v in overrides.items():
        cmd += ["-p", f"{k}:={v}"]
    rec.clear()
    rec.events, rec.emergencies, rec.statuses = [], [], []
    with log.open("a") as fh:
        sim = subprocess.Popen(cmd, env=env, stdout=fh, stderr=subprocess.STDOUT, start_new_session=True)
    try:
        spin_until(rec, lambda: rec.event("auto_engaged") is not None or rec.event("flight_ended") is not None
                   or sim.poll() is not None, timeout_s)
    finally:
        if sim.poll() is None:
            os.killpg(sim.pid, signal.SIGINT)
        try:
            sim.wait(timeout=15)
        except subprocess.TimeoutExpired:
            os.killpg(sim.pid, signal.SIGKILL)
    events, emergencies, statuses = list(rec.events), list(rec.emergencies), list(rec.statuses)
    spin_until(rec, lambda: False, 1.0)  # drain what the stopped simulator still had in flight, then forget it
    rec.clear()
    rec.events, rec.emergencies, rec.statuses = events, emergencies, statuses
    out = dict(case)
    failed, received, auto = rec.event("engine_out"), rec.event("mission_received"), rec.event("auto_engaged")
    mine = [e for e in rec.emergencies if e.get("evidence")]
    if failed is None:
        return {**out, "outcome": f"no engine failure event (simulator exit code {sim.returncode})"}
    t0 = float(failed["sim_time_s"])
    if mine:
        ev = mine[-1]["evidence"]
        out["signal"] = ev["signal"]
        out["detection_s"] = round(float(ev["detected_vehicle_time_s"]) - t0, 3)
    if received is not None:
        out["accepted_s"] = round(float(received["sim_time_s"]) - t0, 3)
    if auto is not None:
        out["auto_s"] = round(float(auto["sim_time_s"]) - t0, 3)
    out["outcome"] = "auto" if auto is not None else "no detection" if not mine else "no mission"
    if auto is None:
        out["planner_said"] = [f"{s['phase']}: {s.get('error_name', '')} {s.get('error_msg', '')}"[:200]
                               for s in rec.statuses if s["phase"] in ("failed", "final")][-3:]
    return out


def stats(values: list[float]) -> dict:
    if not values:
        return {"n": 0}
    v = sorted(values)
    p95 = v[min(len(v) - 1, int(round(0.95 * (len(v) - 1))))]
    return {"n": len(v), "median_s": round(statistics.median(v), 2), "p95_s": round(p95, 2), "max_s": round(v[-1], 2)}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--cases", type=int, default=20)
    ap.add_argument("--autopilot", choices=("ardupilot", "px4"), default="ardupilot")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--case-timeout-s", type=float, default=60.0)
    ap.add_argument("--out", type=Path, default=REPO / "docs" / "benchmarks" / "vehicle")
    args = ap.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    env = workspace_env()
    port = free_udp_port()
    log = args.out / f"failure_to_mission_{args.autopilot}.log"
    log.write_text("")
    suite_cmd = [sys.executable, str(REPO / "launch_scripts" / "aclm_bringup"), "--namespace", NAMESPACE,
                 "--scenario", "dc", "--no-traffic", "--vehicle", f"udpout:127.0.0.1:{port}"]
    t_start = time.monotonic()
    with log.open("a") as fh:
        suite = subprocess.Popen(suite_cmd, stdout=fh, stderr=subprocess.STDOUT, start_new_session=True)
    rclpy.init()
    rec = Recorder()
    results = []
    try:
        if not spin_until(rec, lambda: rec.ready, 180.0):
            print("the planner never became ready; see", log, file=sys.stderr)
            return 1
        rng = random.Random(args.seed)
        for k in tqdm(range(args.cases), desc=f"failure -> mission ({args.autopilot})", unit="case"):
            results.append(run_case(rec, draw_case(rng, k), port, args.autopilot, env, args.case_timeout_s, log))
    finally:
        rec.destroy_node()
        rclpy.try_shutdown()
        os.killpg(suite.pid, signal.SIGINT)
        try:
            suite.wait(timeout=30)
        except subprocess.TimeoutExpired:
            os.killpg(suite.pid, signal.SIGKILL)
    summary = {"autopilot": args.autopilot, "cases": args.cases, "seed": args.seed,
               "runtime_s": round(time.monotonic() - t_start, 1),
               "detection": stats([r["detection_s"] for r in results if "detection_s" in r]),
               "failure_to_mission_accepted": stats([r["accepted_s"] for r in results if "accepted_s" in r]),
               "failure_to_auto": stats([r["auto_s"] for r in results if "auto_s" in r]),
               "signals": sorted({r.get("signal", "none") for r in results}),
               "not_handed_off": [r for r in results if r["outcome"] != "auto"]}
    (args.out / f"failure_to_mission_{args.autopilot}.json").write_text(
        json.dumps({"summary": summary, "cases": results}, indent=1))
    print(json.dumps(summary, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
