"""What a running engine looks like on the link, per airframe: the engine-out detector's data.

One YAML file per airframe in ``aclm_planner/data/engines/`` (``load_engine_profile("c182_jsbsim")``
or a path); the keys are the fields of :class:`EngineProfile` (unknown keys are refused).

- RPM: a failure is an engine speed below ``rpm_floor_rpm`` with the commanded throttle at or
  above ``rpm_throttle_gate_pct``, below ``rpm_idle_floor_rpm`` at any throttle (0 = no such
  rule: an engine that stops at idle, like the SITL plane's), or a fall by more than
  ``rpm_drop_fraction`` below the median speed of the last ``rpm_reference_s`` at throttles no
  higher than now (a throttle chop lowers the speed and is not judged); held for ``rpm_hold_s``.
- Energy: the specific excess power a running engine gives at a commanded throttle,
  ``excess_table`` [(throttle %, m/s)], over the dead-engine glide of the airframe's polar at
  the same airspeed. A failure is a measured energy-height rate that delivers less than
  ``energy_fail_fraction`` of it for ``energy_hold_s``, judged only where the table expects at
  least ``energy_min_expected_mps`` (at idle a dead and a live engine look alike).
"""
from __future__ import annotations

from dataclasses import dataclass, fields
from pathlib import Path

import yaml

from aclm_msgs_json.error_codes import AclmError

__all__ = ["EngineProfile", "EngineProfileError", "load_engine_profile", "ENGINE_DIR"]

ENGINE_DIR = Path(__file__).resolve().parents[1] / "data" / "engines"


class EngineProfileError(AclmError):
    """An engine profile file is missing, malformed or inconsistent."""


@dataclass(frozen=True)
class EngineProfile:
    name: str
    airframe: str
    description: str
    provenance: str
    #: below this airspeed (IAS, m/s) nothing is judged: on the ground, or not flying
    min_airborne_ias_mps: float
    rpm_floor_rpm: float
    rpm_throttle_gate_pct: float
    rpm_idle_floor_rpm: float
    rpm_drop_fraction: float
    rpm_reference_s: float
    rpm_hold_s: float
    excess_table: tuple[tuple[float, float], ...]
    energy_window_s: float
    energy_hold_s: float
    energy_fail_fraction: float
    energy_clear_fraction: float
    energy_min_expected_mps: float

    def __post_init__(self) -> None:
        t = self.excess_table
        if len(t) < 2 or any(b[0] <= a[0] for a, b in zip(t, t[1:])) or not 0.0 <= t[0][0] < t[-1][0] <= 100.0:
            raise EngineProfileError(f"{self.name}: excess_table needs >= 2 rows of increasing throttle % in [0, 100]")
        if not 0.0 < self.energy_fail_fraction < self.energy_clear_fraction <= 1.5:
            raise EngineProfileError(f"{self.name}: need 0 < energy_fail_fraction < energy_clear_fraction")
        if not 0.0 < self.rpm_drop_fraction < 1.0:
            raise EngineProfileError(f"{self.name}: rpm_drop_fraction must be in (0, 1)")

    def expected_excess_mps(self, throttle_pct: float) -> float:
        """Specific excess power (m/s of energy height) a running engine gives at ``throttle_pct``."""
        t = self.excess_table
        x = min(max(throttle_pct, t[0][0]), t[-1][0])
        for (x0, y0), (x1, y1) in zip(t, t[1:]):
            if x <= x1:
                return y0 + (y1 - y0) * (x - x0) / (x1 - x0)
        return t[-1][1]


def load_engine_profile(name_or_path: str | Path) -> EngineProfile:
    """Load a shipped profile by name or a YAML file by path; :class:`EngineProfileError` names the problem."""
    text = str(name_or_path)
    path = Path(text) if text.endswith((".yaml", ".yml")) or "/" in text else ENGINE_DIR / f"{text}.yaml"
    if not path.is_file():
        shipped = sorted(p.stem for p in ENGINE_DIR.glob("*.yaml"))
        raise EngineProfileError(f"engine profile {text!r} not found at {path}; shipped: {', '.join(shipped)}")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise EngineProfileError(f"engine profile {path} is not valid YAML: {exc}") from exc
    names = {f.name for f in fields(EngineProfile)}
    if not isinstance(data, dict) or set(data) != names:
        got = set(data) if isinstance(data, dict) else set()
        raise EngineProfileError(f"engine profile {path}: missing {sorted(names - got)}, unknown {sorted(got - names)}")
    try:
        data["excess_table"] = tuple((float(a), float(b)) for a, b in data["excess_table"])
        for f in fields(EngineProfile):
            if f.type == "float":
                data[f.name] = float(data[f.name])
        return EngineProfile(**data)
    except (TypeError, ValueError) as exc:
        raise EngineProfileError(f"engine profile {path}: {exc}") from exc
