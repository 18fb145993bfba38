"""Unit conversions at the message edge: messages are SI, the libraries use feet and knots."""
from __future__ import annotations

FT_PER_M = 1.0 / 0.3048
M_PER_FT = 0.3048
KT_PER_MPS = 1.0 / 0.514444
MPS_PER_KT = 0.514444


def m_to_ft(value_m: float) -> float:
    return value_m * FT_PER_M


def ft_to_m(value_ft: float) -> float:
    return value_ft * M_PER_FT


def mps_to_kt(value_mps: float) -> float:
    return value_mps * KT_PER_MPS


def kt_to_mps(value_kt: float) -> float:
    return value_kt * MPS_PER_KT
