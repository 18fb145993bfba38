"""What a running engine looks like on the link, per airframe: the engine-out detector's data.

One YAML file per airframe in ``aclm_planner/data/engines/`` (``load_engine_profile("c182_jsbsim")``
or a path); the keys are the fields of :class:`EngineProfile` (unknown keys are refused).

- RPM: a failure is an engine speed below ``rpm_floor_rpm`` with the commanded throttle at or
  above ``rpm_throttle_gate_pct``, below ``rpm_idle_floor_rpm`` at any throttle (0 = no such
  rule: an engine that stops at idle, like the SITL plane's), or more than ``rpm_drop_fraction``
  below ``rpm_table`` [(throttle %, rev/min)], the slowest a running engine turns at a throttle
  anywhere in the envelope, at the *lowest* throttle of the last ``rpm_reference_s`` (a chop
  lowers the expectation at once, a push only once the engine had time to spool up); or, with
  the throttle held within 3 % for ``rpm_reference_s``, a fall by more than
  ``rpm_steady_drop_fraction`` below that window's median; held for ``rpm_hold_s``.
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
    rpm_table: tuple[tuple[float, float], ...]
    #: with the throttle held, a fall by more than this fraction below the last seconds' median
    rpm_steady_drop_fraction: float
    excess_table: tuple[tuple[float, float], ...]
    energy_window_s: float
    energy_hold_s: float
    energy_fail_fraction: float
    energy_clear_fraction: float
    energy_min_expected_mps: float
    #: the spread of the airspeed sensor against the ground velocity minus the wind (m/s) up to
    #: which the air counts as calm
    energy_calm_spread_mps: float
    #: the window (s) used in rough air, or before the air has been measured
    energy_rough_window_s: float
    #: in rough air, the lowest commanded throttle (%) at which the energy is judged at all
    energy_rough_min_throttle_pct: float

    def __post_init__(self) -> None:
        for key in ("excess_table", "rpm_table"):
            t = getattr(self, key)
            if len(t) < 2 or any(b[0] <= a[0] for a, b in zip(t, t[1:])) or not 0.0 <= t[0][0] < t[-1][0] <= 100.0:
                raise EngineProfileError(f"{self.name}: {key} needs >= 2 rows of increasing throttle % in [0, 100]")
        if not 0.0 < self.energy_fail_fraction < self.energy_clear_fraction <= 1.5:
            raise EngineProfileError(f"{self.name}: need 0 < energy_fail_fraction < energy_clear_fraction")
        if not 0.0 < self.rpm_drop_fraction < 1.0:
            raise EngineProfileError(f"{self.name}: rpm_drop_fraction must be in (0, 1)")

    def expected_excess_mps(self, throttle_pct: float) -> float:
        """Specific excess power (m/s of energy height) a running engine gives at ``throttle_pct``."""
        return _interp_table(self.excess_table, throttle_pct)

    def slowest_running_rpm(self, throttle_pct: float) -> float:
        """The slowest a running engine turns at ``throttle_pct`` anywhere in the envelope, rev/min."""
        return _interp_table(self.rpm_table, throttle_pct)


def _interp_table(t: tuple[tuple[float, float], ...], x_in: float) -> float:
    """Piecewise-linear in the table's first column, held at its ends."""
    x = min(max(x_in, t[0][0]), t[-1][0])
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
        for key in ("excess_table", "rpm_table"):
            data[key] = tuple((float(a), float(b)) for a, b in data[key])
        for f in fields(EngineProfile):
            if f.type == "float":
                data[f.name] = float(data[f.name])
        return EngineProfile(**data)
    except (TypeError, ValueError) as exc:
        raise EngineProfileError(f"engine profile {path}: {exc}") from exc
