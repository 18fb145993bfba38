"""The ground-station page in a real headless Chromium during a semi-autonomous demo run.

``launch_scripts/aclm_demo --semi-auto`` runs the suite with ``gcs_web_node`` and the bridge in
``semi_auto`` mode; Debian's ``chromium`` + ``chromium-driver`` (installed by scripts/setup.sh)
open the page through selenium. Checked on the page: the plan polyline and the aircraft marker
appear and move; bad requests (malformed, unknown plan id, unreachable site) are errors on the
page and the bridge hands nothing off for them; "Use alternative" makes the bridge upload the
final plan's alternative (its hand-off status names the alternative, chosen by the pilot); "fly
to" another ranked site makes the planner plan to it and the bridge hand that plan off. Live
traffic: ``aclm-adsb-replay`` serves a synthetic intruder as SBS-1 to the demo's ``traffic_node``;
the page draws it (marker, label, velocity vector, predicted band) and moves it, and shows the
final plan's separation verdict. A screenshot is saved to out/gcs_web/.
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
from ros_testing import stop_process_group

pytestmark = [pytest.mark.ros, pytest.mark.slow]
REPO = Path(__file__).resolve().parents[1]
CHROMIUM = shutil.which("chromium")
CHROMEDRIVER = shutil.which("chromedriver")
webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed (make setup)")
if CHROMIUM is None or CHROMEDRIVER is None:
    pytest.skip("Debian chromium/chromium-driver are not installed (scripts/setup.sh installs them as root)",
                allow_module_level=True)


class Demo:
    """The demo as a subprocess; its timeline lines are collected by a reader thread."""

    def __init__(self, out: Path, *extra: str) -> None:
        # a steady wind: the pilot's choices are the subject; the demo's scripted wind shift would
        # start in-flight replans that race the site choice (one CI run lost that race under load)
        cmd = [sys.executable, str(REPO / "launch_scripts" / "aclm_demo"), "--semi-auto", "--choice-timeout-s",
               "120", "--time-scale", "20", "--timeout-s", "240", "--wind-shift", "none", "--out", str(out), *extra]
        self.proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                                     start_new_session=True)
        self.lines: list[str] = []
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        for line in self.proc.stdout:
            self.lines.append(line.rstrip())

    def wait_for(self, text: str, timeout_s: float) -> str:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            for line in list(self.lines):
                if text in line:
                    return line
            if self.proc.poll() is not None:
                break
            time.sleep(0.1)
        raise AssertionError(f"demo never printed {text!r}:\n" + "\n".join(self.lines[-60:]))

    def timeline(self) -> str:
        return "\n".join(self.lines)

    def stop(self) -> None:
        if self.proc.poll() is None:
            os.killpg(self.proc.pid, signal.SIGINT)
            try:
                self.proc.wait(timeout=30)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)


def _browser():
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    opts = Options()
    opts.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu",
                "--window-size=1500,950", "--no-proxy-server", "--disable-background-networking"):
        opts.add_argument(arg)
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)


def _free_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


#: the intruder: east-bound at 9000 ft along 38.83 N, 3 NM south of the demo's glide and above it,
#: so that it is on the map and never in conflict (the choices below stay the planner's own)
INTRUDER = "crossing:38.83,-76.90,9000,0,300"


def _replay_intruder(port: int) -> subprocess.Popen:
    from aclm_msgs_json.ros_run import resolve_executable, workspace_env

    env = workspace_env()
    return subprocess.Popen([str(resolve_executable("aclm_airspace", "aclm-adsb-replay", env)), "synthetic",
                             "--intruder", INTRUDER, "--format", "sbs", "--port", str(port), "--wait-s", "180"],
                            env={**env, "ROS_DOMAIN_ID": os.environ.get("ROS_DOMAIN_ID", "0")},
                            stdout=subprocess.DEVNULL, stderr=subprocess.STDOUT, start_new_session=True)


def _until(predicate, timeout_s: float, what: str, poll_s: float = 0.2):
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        value = predicate()
        if value:
            return value
        time.sleep(poll_s)
    raise AssertionError(f"timed out after {timeout_s:.0f} s waiting for {what}")


def test_page_shows_the_plans_and_the_pilots_alternative_and_site_are_uploaded(tmp_path):
    shots = REPO / "out" / "gcs_web"
    shots.mkdir(parents=True, exist_ok=True)
    sbs_port = _free_tcp_port()
    replay = _replay_intruder(sbs_port)
    demo = Demo(tmp_path, "--set", f"traffic_node.sbs_port={sbs_port}")
    driver = None
    try:
        url = demo.wait_for("GROUND STATION  open ", 120).split("open ", 1)[1].split()[0]
        driver = _browser()
        driver.get(url)
        js = driver.execute_script
        _until(lambda: js("return document.querySelectorAll('path.nofly').length") > 0, 20,
               "the prohibited areas from airspace/layers")
        # the plan: provisional first, then the final plan; both polylines drawn
        demo.wait_for("AWAITING CHOICE", 90)
        _until(lambda: js("return document.querySelector('path.plan-final') !== null"), 10, "the final plan polyline")
        assert js("return document.querySelector('path.plan-provisional') !== null")
        assert js("return window.gcs.stats.planUpdates") >= 2  # provisional, then final: the plan updated
        final_d = js("return document.querySelector('path.plan-final').getAttribute('d')")
        assert final_d and final_d.count("L") >= 2
        # the aircraft marker appears and moves
        marker_d = _until(lambda: js("var m = document.querySelector('path.aircraft-marker');"
                                     "return m && m.getAttribute('d')"), 10, "the aircraft marker")
        updates = js("return window.gcs.stats.aircraftUpdates")
        # an update may land between reading the marker and the count: wait for a later one that moves it
        _until(lambda: js("return window.gcs.stats.aircraftUpdates") > updates and
               js("return document.querySelector('path.aircraft-marker').getAttribute('d')") != marker_d,
               15, "the aircraft marker to move")
        final_id = js("return window.gcs.finalId")
        assert final_id.endswith(".final")
        assert js("return window.gcs.plans[arguments[0]].alternative !== null", final_id), "no alternative to choose"

        # live traffic: the intruder's marker, label, 60 s vector and predicted band, moving with traffic/tracks
        _until(lambda: js("return document.querySelectorAll('path.traffic-track').length") >= 1, 20,
               "the live traffic marker")
        assert js("return document.querySelectorAll('path.traffic-band').length") >= 1
        assert js("return document.querySelectorAll('path.traffic-vector').length") >= 1
        labels = js("return [...document.querySelectorAll('.traffic-label')].map(e => e.textContent)")
        assert "SYN0 090" in labels, labels
        first = js("return window.gcs.traffic.tracks.find(t => t.icao24 === '5e0000')")
        assert first["source"] == "sbs" and first["course_deg"] == pytest.approx(90.0, abs=0.2)
        assert first["ground_speed_kt"] == pytest.approx(120.0, abs=0.5) and abs(first["lat_deg"] - 38.83) < 0.01
        updates = js("return window.gcs.stats.trafficUpdates")
        _until(lambda: js("var t = window.gcs.traffic.tracks.find(t => t.icao24 === '5e0000');"
                          "return t && t.lon_deg > arguments[0] + 0.002", first["lon_deg"]), 20,
               "the intruder to move east")
        assert js("return window.gcs.stats.trafficUpdates") > updates
        assert "SYN0" in driver.find_element("id", "traffic-list").text
        # the final plan's separation verdict, beside the validator's, and in its table row
        verdict = js("return window.gcs.plans[arguments[0]].traffic", final_id)
        assert verdict["n_tracks"] == 1 and verdict["minima_kept"], verdict
        assert "traffic separation: kept" in driver.find_element("id", "traffic-verdict").text
        assert js("return document.querySelector(`#plans tr[data-plan='${arguments[0]}'] td.traffic-cell`)"
                  ".textContent", final_id) == "kept"

        # bad input: an error on the page each, and the bridge hands nothing off
        unreachable = js("var s = window.gcs.sites.sites.filter(x => !x.reachable)[0];"
                         "return s ? s.runway_end : null")
        assert unreachable, "the dc ranking near DCA has unreachable runway ends"
        bad = ["{not json", json.dumps({"type": "choice", "option": "final", "plan_id": "no-such-plan"}),
               json.dumps({"type": "choice", "option": "sideways", "plan_id": final_id}),
               json.dumps({"type": "choice", "option": "site", "plan_id": final_id,
                           "site": {"airport_ident": unreachable["airport_ident"], "runway": unreachable["runway"]}})]
        expect = ["INVALID_MESSAGE", "CHOICE_UNKNOWN_PLAN", "INVALID_MESSAGE", "CHOICE_SITE_NOT_REACHABLE"]
        for text in bad:
            js("window.gcs.send(arguments[0])", text)
        _until(lambda: js("return window.gcs.errors.length") >= len(bad), 10, "the errors on the page")
        names = js("return window.gcs.errors.map(e => e.name)")
        assert names[:len(bad)] == expect, names
        errors_text = driver.find_element("id", "errors").text
        assert "CHOICE_UNKNOWN_PLAN" in errors_text and "no-such-plan" in errors_text
        time.sleep(1.0)
        assert "] CHOICE" not in demo.timeline() and "MISSION UPLOADED" not in demo.timeline(), demo.timeline()

        # the pilot chooses the alternative: the bridge uploads it
        driver.find_element("id", "btn-alternative").click()
        chosen = demo.wait_for("] CHOICE  ", 15)
        assert f"{final_id}.alt chosen by pilot" in chosen, demo.timeline()
        uploaded = demo.wait_for("MISSION UPLOADED", 30)
        alt_items = len(js("return window.gcs.plans[arguments[0]].alternative.waypoints", final_id))
        assert alt_items >= 2 and "items" in uploaded
        _until(lambda: js("return window.gcs.handoff && window.gcs.handoff.plan_id") == f"{final_id}.alt", 10,
               "the page to show the alternative's hand-off")
        assert js("return window.gcs.handoff.chosen_by") == "pilot"
        assert "chosen by pilot" in driver.find_element("id", "handoff").text
        _until(lambda: js("return window.gcs.activePlanId") == f"{final_id}.alt", 5, "the profile to follow it")
        time.sleep(1.0)  # one more redraw of the aircraft and profile for the picture
        driver.save_screenshot(str(shots / "gcs_web_semi_auto.png"))
        assert (shots / "gcs_web_semi_auto.png").stat().st_size > 10000

        # then another ranked site: the planner plans to it, the bridge hands that plan off
        # found and clicked in one script: the list is redrawn whenever sites/ranked is re-published
        site = tuple(js("var f = window.gcs.plans[arguments[0]].site;"
                        "var b = [...document.querySelectorAll('.btn-site')].find("
                        "  x => x.dataset.airport !== f.airport_ident || x.dataset.runway !== f.runway);"
                        "b.click(); return [b.dataset.airport, b.dataset.runway];", final_id))
        site_plan_id = _until(lambda: js("return Object.keys(window.gcs.plans).find(k => k.includes('.site.'))"),
                              40, "the planner's plan to the chosen site")
        assert site_plan_id.startswith(final_id.removesuffix("final") + "site.")
        plan = js("return window.gcs.plans[arguments[0]]", site_plan_id)
        assert (plan["site"]["airport_ident"], plan["site"]["runway"]) == site and plan["validity"]["valid"]
        assert js("return document.querySelector('path.plan-site') !== null")
        done = _until(lambda: js("var h = window.gcs.handoffs[arguments[0]]; return h && h.step === 'done' && h",
                                 site_plan_id), 30, "the site plan's hand-off")
        assert done["chosen_by"] == "pilot" and done["ok"]
        assert f"CHOICE  {site_plan_id} chosen by pilot" in demo.wait_for(site_plan_id + " chosen by", 10)
    finally:
        if driver is not None:
            driver.quit()
        demo.stop()
        stop_process_group(replay)
