"""ROS domain ids for tests: one per test module (conftest) and one per in-process harness that asks.

Ids come from one shuffled cycle over 1..200, from a random start so that two suites on one machine
rarely meet; ids above 200 are left alone (Fast DDS port arithmetic tops out at 232). This module
imports no rclpy: conftest uses it before the ROS environment is applied.
"""
from __future__ import annotations

import itertools
import random

_DOMAIN_IDS = itertools.cycle(random.sample(range(1, 201), 200))


def fresh_domain_id() -> int:
    """The next unused ROS domain id of this test session (the cycle repeats after 200)."""
    return next(_DOMAIN_IDS)
