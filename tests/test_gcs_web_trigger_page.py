"""The page's "Declare engine failure" button in a real headless Chromium, against gcs_web_node
on a real rclpy graph (in this process): one click only arms, cancel sends nothing, a confirmed
click publishes one ``emergency/request``, and the page then shows the emergency that follows.

Debian's ``chromium`` + ``chromium-driver`` (scripts/setup.sh) through selenium, as in
test_gcs_web_page.py; the page is loaded from the tokened URL the node announces on gcs/state.
"""
from __future__ import annotations

import shutil

import pytest
from msg_samples import sample

pytestmark = [pytest.mark.ros]
CHROMIUM = shutil.which("chromium")
CHROMEDRIVER = shutil.which("chromedriver")
webdriver = pytest.importorskip("selenium.webdriver", reason="selenium is not installed (make setup)")
if CHROMIUM is None or CHROMEDRIVER is None:
    pytest.skip("Debian chromium/chromium-driver are not installed (scripts/setup.sh installs them as root)",
                allow_module_level=True)


def _browser():
    from selenium.webdriver.chrome.options import Options
    from selenium.webdriver.chrome.service import Service

    opts = Options()
    opts.binary_location = CHROMIUM
    for arg in ("--headless=new", "--no-sandbox", "--disable-dev-shm-usage", "--disable-gpu",
                "--window-size=1500,950", "--no-proxy-server", "--disable-background-networking"):
        opts.add_argument(arg)
    return webdriver.Chrome(service=Service(CHROMEDRIVER), options=opts)


def test_the_button_needs_a_confirmation_and_then_sends_one_request_and_shows_the_emergency(tmp_path):
    from rclpy.parameter import Parameter
    from ros_domains import fresh_domain_id
    from ros_testing import RosHarness

    from aclm_msgs_json import encode
    from aclm_msgs_json.ros.qos import EMERGENCY_SUB_QOS, RELIABLE_QOS
    from aclm_planner.nodes.gcs_web_node import GcsWebNode

    h = RosHarness(domain_id=fresh_domain_id())
    node = GcsWebNode(context=h.context, parameter_overrides=[Parameter("port", value=0)])
    h.add(node)
    records = h.record("emergency/request", RELIABLE_QOS, expect="emergency_request")
    driver = None
    try:
        assert h.spin_until(lambda: node.emergency_request_pub.get_subscription_count() >= 1, 10)
        driver = _browser()
        driver.get(node.state.current["info"]["url"])
        js = driver.execute_script
        assert h.spin_until(lambda: js("return document.getElementById('conn').textContent") == "live", 20)

        # one click arms only; cancel sends nothing
        driver.find_element("id", "btn-engine-failure").click()
        assert h.spin_until(lambda: js("return !document.getElementById('engine-confirm').hidden"), 10)
        assert "s" in driver.find_element("id", "engine-confirm-left").text  # the time left to confirm
        driver.find_element("id", "btn-engine-cancel").click()
        assert js("return window.gcs.armed") is None
        assert "cancelled: nothing sent" in driver.find_element("id", "emergency-log").text

        # click, then confirm: one request, the first and only one published
        driver.find_element("id", "btn-engine-failure").click()
        assert h.spin_until(lambda: js("return !document.getElementById('engine-confirm').hidden"), 10)
        driver.find_element("id", "btn-engine-confirm").click()
        assert h.spin_until(lambda: len(records) >= 1, 10), "no emergency/request published"
        assert len(h.raw["emergency/request"]) == 1
        assert (records[0]["source"], records[0]["kind"]) == ("gcs", "engine_out")
        assert "operator" in records[0]["reason"]
        assert h.spin_until(lambda: js("return window.gcs.emergencyRequests.length") == 1, 10)
        assert "request sent: engine_out" in driver.find_element("id", "emergency-log").text

        # the vehicle turns it into an emergency: the page shows it
        h.publisher("emergency", EMERGENCY_SUB_QOS).publish(encode(sample("emergency")))
        assert h.spin_until(lambda: js("return window.gcs.emergency && window.gcs.emergency.emergency_id")
                            == "eo-1", 15), "the page never showed the emergency"
        assert "emergency eo-1: engine_out" in driver.find_element("id", "emergency-log").text
        assert driver.find_element("id", "emergency").text.startswith("engine_out eo-1")
        driver.save_screenshot(str(tmp_path / "gcs_engine_failure.png"))
        assert len(h.raw["emergency/request"]) == 1 and node.counts["refused_origin"] == 0
    finally:
        if driver is not None:
            driver.quit()
        node.destroy_node()
        h.close()
