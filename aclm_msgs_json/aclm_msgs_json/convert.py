"""Unit conversions at the message edge: messages are SI, the libraries use feet and knots."""
from __future__ import annotations

from aclm_msgs_json.units import FT_TO_M, KT_TO_MS, M_TO_FT, MS_TO_KT


def m_to_ft(value_m: float) -> float:
    return value_m * M_TO_FT


def ft_to_m(value_ft: float) -> float:
    return value_ft * FT_TO_M


def mps_to_kt(value_mps: float) -> float:
    return value_mps * MS_TO_KT


def kt_to_mps(value_kt: float) -> float:
    return value_kt * KT_TO_MS
