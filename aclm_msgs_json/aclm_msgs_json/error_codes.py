"""Enumerated codes shared by every ACLM node (modelled on Nav2's planner-server codes).

Codes are grouped in blocks of 100 per package so that a code says who raised it:
0 = success, 1xx = message/contract errors, 2xx = airspace, 3xx = planner, 4xx = MAVLink
hand-off, 5xx = a pilot's choice (``plan/choice``, semi-autonomous mode). Every status message
carries both ``error_code`` and a human ``error_msg``.

:class:`AclmError` is the base of every domain error of the three packages: it carries the
``error_code`` a node publishes and the human ``message``, so a node catches one type.
"""
from __future__ import annotations

from enum import Enum, IntEnum


class PlanErrorCode(IntEnum):
    """Why a plan request did not produce a valid final plan (0 = it did)."""

    NONE = 0
    # 1xx: contract
    INVALID_MESSAGE = 101
    # 2xx: airspace
    SCENARIO_NOT_LOADED = 201
    QUERY_TOO_LARGE = 202
    # 3xx: planner
    UNKNOWN = 300
    NOT_READY = 301
    NO_STATE = 302
    STALE_STATE = 303
    STATE_OUTSIDE_REGION = 304
    WIND_OUT_OF_RANGE = 305
    START_IN_PROHIBITED = 306  # reference exit flag -2
    NO_REACHABLE_SITE = 307  # reference exit flag -1
    OPEN_LIST_EXHAUSTED = 308  # reference exit flag -3
    ITERATION_LIMIT = 309  # reference exit flag 2 before the Dubins fallback
    TIMEOUT = 310
    NO_VALID_PATH = 311
    VALIDATION_FAILED = 312
    SUPERSEDED = 313
    CANCELED = 314
    # 4xx: MAVLink hand-off
    LINK_TIMEOUT = 401
    MISSION_NACK = 402
    PLAN_INVALID_NOT_UPLOADED = 403
    # 5xx: a pilot's choice (plan/choice); a refused choice changes nothing
    CHOICE_UNKNOWN_PLAN = 501  # names a plan this node has not seen (or of another emergency)
    CHOICE_NO_ALTERNATIVE = 502  # "alternative" chosen, but the plan carries none
    CHOICE_SITE_NOT_REACHABLE = 503  # the site is not among the reachable ranked sites
    CHOICE_NOT_AWAITED = 504  # a site choice while the planner still plans: refused, not queued


class AclmError(ValueError):
    """Base of every ACLM domain error: bad input or data, with the code a node reports.

    ``error_code`` is a :class:`PlanErrorCode`: the class default, or the one given as
    ``error_code=`` for this instance. ``message`` is the human text (``str(exc)``). It is a
    ``ValueError``, so callers that caught the specific errors as ``ValueError`` still do.

    >>> exc = AclmError("state is stale", error_code=PlanErrorCode.STALE_STATE)
    >>> exc.error_code.name, exc.message, isinstance(exc, ValueError)
    ('STALE_STATE', 'state is stale', True)
    """

    error_code: PlanErrorCode = PlanErrorCode.UNKNOWN

    def __init__(self, *args: object, error_code: PlanErrorCode | None = None) -> None:
        super().__init__(*args)
        if error_code is not None:
            self.error_code = PlanErrorCode(error_code)

    @property
    def message(self) -> str:
        return str(self)


class PlanOutcome(IntEnum):
    """Outcome of the multi-site driver; values equal the reference code's exit flags."""

    BEST_SITE = 0
    ALTERNATE_SITE = 1
    DUBINS_FALLBACK = 2
    UNREACHABLE = -1
    NEAR_PROHIBITED = -2
    OPEN_LIST_EXHAUSTED = -3


class PlanPhase(str, Enum):
    UNCONFIGURED = "unconfigured"
    WARMING_UP = "warming_up"
    READY = "ready"
    PLANNING = "planning"
    PROVISIONAL = "provisional"
    FINAL = "final"
    FAILED = "failed"
    SUPERSEDED = "superseded"
    CANCELED = "canceled"


class HandoffStep(str, Enum):
    REJECTED_PLAN = "rejected_plan"
    EXPORT = "export"  # QGC WPL file export (beside the upload, never instead of it)
    VERIFYING = "verifying"  # reading the mission back when the final MISSION_ACK was lost
    CONNECTING = "connecting"
    CHECK_PARAMS = "check_params"  # autopilot parameters the mission depends on (PX4 FW_LND_ANG)
    CLEARING = "clearing"
    UPLOADING = "uploading"
    ACCEPTED = "accepted"
    FEASIBILITY = "feasibility"  # the autopilot's verdict after the ACK (PX4 MISSION_CURRENT.mission_state)
    SET_CURRENT = "set_current"
    MODE_AUTO = "mode_auto"
    DONE = "done"
    FAILED = "failed"
    AWAITING_CHOICE = "awaiting_choice"  # semi-autonomous: the final plan is held for the pilot's choice
    CHOICE = "choice"  # a choice was taken (result = who chose) or refused (ok false)
