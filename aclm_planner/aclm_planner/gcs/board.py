"""What the ground-station page shows, and the check of every choice it sends (no ROS, no server).

:class:`GcsBoard` keeps the newest message of each kind the page draws (airspace layers and
summary, ranked sites, emergency, hand-off state, live traffic as
:func:`aclm_planner.gcs.traffic_layer.traffic_event` draws it), the aircraft's recent track, and the plans
and statuses of the current emergency. :meth:`GcsBoard.update` turns one decoded message into
the event the page receives (``{"type": kind, "data": payload}``); :meth:`GcsBoard.snapshot` is
the list of events that brings a newly opened page up to date.

:meth:`GcsBoard.check_choice` validates what a page sends before anything is published: a
malformed request, a plan that is not a final plan of the current emergency, an alternative
that does not exist, a site that is not reachable in the newest ranking: each is an error
(an enumerated :class:`aclm_msgs_json.PlanErrorCode` with a message) and nothing changes.
"""
from __future__ import annotations

import itertools
import threading
import time
from collections import deque
from typing import Any

from aclm_msgs_json import AclmError, MessageError, PlanErrorCode, make
from aclm_msgs_json.choice import CHOICE_OPTIONS
from aclm_msgs_json.codec import parse_json
from aclm_planner.gcs.traffic_layer import traffic_event

#: Kinds of which the page needs only the newest message.
LATEST_KINDS = ("layers", "summary", "sites", "emergency", "handoff_state", "traffic")
#: Message kind -> the ACLM schema name it is decoded with (the node subscribes to these).
KIND_SCHEMAS = {"layers": "airspace_layers", "summary": "airspace_summary", "sites": "ranked_sites",
                "emergency": "emergency", "handoff_state": "node_state", "state": "aircraft_state",
                "plan": "landing_plan", "plan_status": "plan_status", "handoff_status": "handoff_status",
                "traffic": "traffic_tracks"}
#: Statuses of the current emergency kept for a page that opens late.
MAX_STATUSES = 200
#: Largest request a page may send, in characters.
MAX_REQUEST_CHARS = 4096


class ChoiceRefused(AclmError):
    """A page's request that changes nothing; ``error_code`` is a PlanErrorCode."""

    def __init__(self, code: PlanErrorCode, message: str) -> None:
        super().__init__(message, error_code=code)

    def event(self) -> dict:
        """The ``choice_error`` event shown on the page."""
        return {"type": "choice_error", "data": {"error_code": int(self.error_code), "error_name": self.error_code.name,
                                                 "error_msg": str(self)}}


class GcsBoard:
    """Thread-safe store of the page's data (ROS callbacks write, the web server reads)."""

    def __init__(self, track_points: int = 3000, chooser: str = "gcs_web") -> None:
        self._lock = threading.Lock()
        self._latest: dict[str, dict] = {}
        self._track: deque[dict] = deque(maxlen=max(1, int(track_points)))
        self._plans: dict[str, dict] = {}  # plans of the current emergency, by id, in arrival order
        self._statuses: deque[dict] = deque(maxlen=MAX_STATUSES)
        self.emergency_id = ""
        self.chooser = chooser
        self._choice_ids = itertools.count(1)
        self._session = f"{int(time.time()) % 100000:05d}"  # choice ids stay unique across restarts

    # ------------------------------------------------------------------ messages in
    def update(self, kind: str, payload: dict) -> dict | None:
        """Record a decoded message of ``kind`` (a key of KIND_SCHEMAS); the page event, or None to drop it."""
        with self._lock:
            if kind in ("layers", "summary", "handoff_state"):
                self._latest[kind] = payload
            elif kind == "emergency":
                self._new_emergency(payload["emergency_id"])
                self._latest[kind] = payload
            elif kind == "sites":
                self._latest[kind] = payload
            elif kind == "state":
                self._track.append(_track_point(payload))
            elif kind == "traffic":  # drawn as the page needs it: labels, vectors, predicted bands
                self._latest[kind] = traffic_event(payload)
                return {"type": kind, "data": self._latest[kind]}
            elif kind == "plan":
                eid = payload.get("emergency_id") or ""
                if eid and eid != self.emergency_id:
                    self._new_emergency(eid)
                self._plans[payload["plan_id"]] = payload
            elif kind in ("plan_status", "handoff_status"):
                if kind == "plan_status" and payload["phase"] in ("ready", "warming_up", "unconfigured"):
                    return {"type": kind, "data": payload}  # readiness: shown, not kept per emergency
                self._statuses.append({"type": kind, "data": payload})
            else:
                raise ValueError(f"unknown message kind {kind!r}")
        return {"type": kind, "data": _track_point(payload) if kind == "state" else payload}

    def _new_emergency(self, emergency_id: str) -> None:
        if emergency_id != self.emergency_id:
            self.emergency_id = emergency_id
            self._plans.clear()
            self._statuses.clear()

    def snapshot(self) -> list[dict]:
        """The events that bring a page that opens now up to date, oldest first."""
        with self._lock:
            events = [{"type": k, "data": self._latest[k]} for k in LATEST_KINDS if k in self._latest]
            events.append({"type": "track", "data": list(self._track)})
            events += [{"type": "plan", "data": p} for p in self._plans.values()]
            events += list(self._statuses)
        return events

    # ------------------------------------------------------------------ choices out
    def check_choice(self, text: str) -> dict:
        """The ``plan_choice`` payload a page's request (JSON text) stands for; raises ChoiceRefused.

        The request: ``{"type": "choice", "option": "final" | "alternative" | "site", "plan_id": ...,
        "site": {"airport_ident": ..., "runway": ...}}`` (``site`` for option ``site`` only).
        """
        if not isinstance(text, str) or len(text) > MAX_REQUEST_CHARS:
            raise ChoiceRefused(PlanErrorCode.INVALID_MESSAGE, f"request is not text of at most {MAX_REQUEST_CHARS}"
                                                               " characters")
        try:
            req = parse_json(text)
        except MessageError as exc:
            raise ChoiceRefused(PlanErrorCode.INVALID_MESSAGE, f"request is not JSON: {exc}") from None
        if not isinstance(req, dict) or req.get("type") != "choice":
            raise ChoiceRefused(PlanErrorCode.INVALID_MESSAGE, 'request must be an object with "type": "choice"')
        option, plan_id = req.get("option"), req.get("plan_id")
        if option not in CHOICE_OPTIONS:
            raise ChoiceRefused(PlanErrorCode.INVALID_MESSAGE, f"option must be one of {CHOICE_OPTIONS}, "
                                                               f"got {option!r}"[:300])
        with self._lock:
            plan = self._plans.get(plan_id) if isinstance(plan_id, str) else None
            if plan is None or plan["provisional"]:
                raise ChoiceRefused(PlanErrorCode.CHOICE_UNKNOWN_PLAN,
                                    f"{plan_id!r} is not a final plan of emergency {self.emergency_id or 'none'!r}"
                                    [:300])
            extra: dict[str, Any] = {}
            if option == "alternative" and not plan.get("alternative"):
                raise ChoiceRefused(PlanErrorCode.CHOICE_NO_ALTERNATIVE, f"plan {plan_id} has no alternative")
            if option == "site":
                extra["site"] = self._reachable_site(req.get("site"))
            try:
                return make("plan_choice", stamp_s=time.time(), choice_id=f"g{self._session}-{next(self._choice_ids)}",
                            emergency_id=self.emergency_id, plan_id=plan_id, option=option, chooser=self.chooser,
                            **extra)
            except MessageError as exc:
                raise ChoiceRefused(PlanErrorCode.INVALID_MESSAGE, f"choice breaks the contract: {exc}") from None

    def _reachable_site(self, site: Any) -> dict:
        if not (isinstance(site, dict) and isinstance(site.get("airport_ident"), str)
                and isinstance(site.get("runway"), str)):
            raise ChoiceRefused(PlanErrorCode.INVALID_MESSAGE, 'option "site" needs "site": {"airport_ident", '
                                                               '"runway"}')
        label = f"{site['airport_ident']} {site['runway']}"[:40]
        ranking = self._latest.get("sites")
        for s in (ranking or {}).get("sites", []):
            end = s["runway_end"]
            if end["airport_ident"] == site["airport_ident"] and end["runway"] == site["runway"]:
                if not s["reachable"]:
                    raise ChoiceRefused(PlanErrorCode.CHOICE_SITE_NOT_REACHABLE,
                                        f"site {label} is not reachable: {s['reason']}"[:500])
                return {"airport_ident": end["airport_ident"], "runway": end["runway"]}
        raise ChoiceRefused(PlanErrorCode.CHOICE_SITE_NOT_REACHABLE, f"site {label!r} is not in the newest ranking")


def _track_point(state: dict) -> dict:
    """The part of an aircraft_state the page draws: position, altitude, course, airspeed, time."""
    return {k: state[k] for k in ("stamp_s", "lat_deg", "lon_deg", "alt_msl_m", "course_deg", "airspeed_mps")}
