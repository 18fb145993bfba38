"""The page's manual engine-failure trigger: arm, confirm, one ``emergency_request`` (no ROS).

Declaring an emergency makes the vehicle glide to a landing, so one click must never do it. The
server enforces the confirmation, not only the page: a request goes in two steps,

1. ``{"type": "emergency_request", "step": "arm", "kind": "engine_out"}`` -> the page alone gets
   ``emergency_confirm`` with a single-use ``confirm_id`` valid ``confirm_window_s``;
2. ``{"type": "emergency_request", "step": "confirm", "kind": "engine_out", "confirm_id": ...,
   "reason": "..."}`` within that window -> the ``aclm/emergency_request/v1`` payload to publish.

Anything else (no step, an unknown, used or expired ``confirm_id``, another kind than armed) is
:class:`TriggerRefused` and nothing is published; a confirmed request within ``dedup_window_s`` of
the last one sent (a second tab, a double confirm) is refused as ``DUPLICATE``.
"""
from __future__ import annotations

import secrets
import threading
import time
from collections import OrderedDict
from collections.abc import Callable
from typing import Any

from aclm_msgs_json import AclmError, MessageError, make
from aclm_msgs_json.codec import parse_json

#: The request ``type`` this module answers.
REQUEST_TYPE = "emergency_request"
#: Emergency kinds the page may declare (a subset of the schema's ``kind``).
PAGE_KINDS = ("engine_out",)
#: Seconds a confirm_id stays valid after "arm".
CONFIRM_WINDOW_S = 5.0
#: Seconds after a sent request during which another is not sent again.
DEDUP_WINDOW_S = 5.0
#: Armed, unconfirmed requests kept at once (a page that arms in a loop drops its oldest).
MAX_ARMED = 16
#: Longest reason kept (the schema's maxLength).
MAX_REASON_CHARS = 400
DEFAULT_REASON = "declared on the ground-station page"


class TriggerRefused(AclmError):
    """A trigger request that publishes nothing; ``name`` says why (``INVALID_MESSAGE``,
    ``UNCONFIRMED``, ``DUPLICATE``, ``NOT_READY``)."""

    def __init__(self, name: str, message: str) -> None:
        super().__init__(message)
        self.name = name

    def event(self) -> dict:
        """The ``emergency_request_error`` event shown on the page."""
        return {"type": "emergency_request_error", "data": {"error_name": self.name, "error_msg": str(self)}}


def request_type(text: Any) -> str | None:
    """The ``type`` of a page's request, or None when it is not a JSON object with a string type."""
    if not isinstance(text, str):
        return None
    try:
        req = parse_json(text)
    except MessageError:
        return None
    kind = req.get("type") if isinstance(req, dict) else None
    return kind if isinstance(kind, str) else None


class EmergencyTrigger:
    """Thread-safe two-step trigger; ``clock_s`` (monotonic seconds) is injectable for tests."""

    def __init__(self, confirm_window_s: float = CONFIRM_WINDOW_S, dedup_window_s: float = DEDUP_WINDOW_S,
                 clock_s: Callable[[], float] = time.monotonic) -> None:
        self.confirm_window_s, self.dedup_window_s = float(confirm_window_s), float(dedup_window_s)
        self._clock_s = clock_s
        self._lock = threading.Lock()
        self._armed: OrderedDict[str, tuple[str, float]] = OrderedDict()  # confirm_id -> (kind, expiry)
        self._last_sent_s: float | None = None

    def handle(self, text: str) -> dict:
        """Answer one request: an ``emergency_confirm`` event (step "arm"), or the payload of the
        ``emergency_request`` to publish (step "confirm"). Raises TriggerRefused."""
        req = parse_json(text) if request_type(text) == REQUEST_TYPE else None
        if not isinstance(req, dict):
            raise TriggerRefused("INVALID_MESSAGE", f'request must be a JSON object with "type": "{REQUEST_TYPE}"')
        kind, step = req.get("kind"), req.get("step")
        if kind not in PAGE_KINDS:
            raise TriggerRefused("INVALID_MESSAGE", f"kind must be one of {PAGE_KINDS}, got {kind!r}"[:300])
        if step == "arm":
            return self._arm(kind)
        if step == "confirm":
            return self._confirm(kind, req.get("confirm_id"), req.get("reason"))
        raise TriggerRefused("UNCONFIRMED", 'not confirmed: send "step": "arm", then "step": "confirm" with the '
                                            f"confirm_id within {self.confirm_window_s:.0f} s")

    def _arm(self, kind: str) -> dict:
        confirm_id = secrets.token_urlsafe(12)
        with self._lock:
            self._armed[confirm_id] = (kind, self._clock_s() + self.confirm_window_s)
            while len(self._armed) > MAX_ARMED:
                self._armed.popitem(last=False)
        return {"type": "emergency_confirm", "data": {"kind": kind, "confirm_id": confirm_id,
                                                      "window_s": self.confirm_window_s}}

    def _confirm(self, kind: str, confirm_id: Any, reason: Any) -> dict:
        if reason is None:
            reason = DEFAULT_REASON
        if not isinstance(reason, str):
            raise TriggerRefused("INVALID_MESSAGE", "reason must be text")
        with self._lock:
            now_s = self._clock_s()
            armed = self._armed.pop(confirm_id, None) if isinstance(confirm_id, str) else None
            if armed is None or armed[1] < now_s or armed[0] != kind:
                # why it failed matters less than that it did: the page arms again
                raise TriggerRefused("UNCONFIRMED", f"not confirmed: confirm_id unknown, used or older than "
                                                    f"{self.confirm_window_s:.0f} s; arm again")
            if self._last_sent_s is not None and now_s - self._last_sent_s < self.dedup_window_s:
                raise TriggerRefused("DUPLICATE", f"an emergency request was sent {now_s - self._last_sent_s:.1f}"
                                                  f" s ago: not sent again (repeat after {self.dedup_window_s:.0f} s)")
            try:
                payload = make("emergency_request", stamp_s=time.time(), source="gcs", kind=kind,
                               reason=reason[:MAX_REASON_CHARS])
            except MessageError as exc:
                raise TriggerRefused("INVALID_MESSAGE", f"request breaks the contract: {exc}") from None
            self._last_sent_s = now_s
        return payload
