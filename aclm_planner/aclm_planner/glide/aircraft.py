"""Airframe parameter sets (engine-out glide performance) loaded from YAML files.

An airframe is data: one YAML file per aircraft under ``aclm_planner/data/airframes/``
(``load_airframe("c182_paper")``) or anywhere on disk (``load_airframe("/path/x.yaml")``).

File format (SI for the polar, knots/feet/degrees for the flight quantities):

================================  ========  ==================================================
key                               required  meaning
================================  ========  ==================================================
``name``                          yes       identifier, e.g. ``c182_paper``
``description``                   yes       one paragraph: what this parameter set is
``provenance``                    yes       where every number comes from (file, fit, flight)
``mass_kg``                       yes       gliding mass m, kg
``wing_area_m2``                  yes       reference wing area S, m^2
``cd0``                           yes       zero-lift drag coefficient C_D0 (clean)
``k_induced``                     yes       induced-drag factor k: C_D = C_D0 + k C_L^2
``v_bg_kt``                       yes       best-glide true airspeed v_bg, kt
``v_fe_kt``                       yes       max flap-extended speed v_FE (steepest glide), kt
``v_ref_kt``                      no        reference airspeed v*, kt; default (v_bg+v_FE)/2
``turn_radius_ft``                yes       ground turn radius R of planned turns, ft
``bank_limit_deg``                yes       maximum bank angle phi_max, deg
``gamma_turn_nominal_deg``        yes       nominal turn glide angle gamma_T, deg (positive down)
``density_altitude_ft``           no        ISA density altitude of the polar, ft; default 0
``max_wind_kt``                   no        the airframe's stated strongest steady wind, kt
                                            (a hard stop, ``WindOutOfRange`` above); default:
                                            none stated, the polar model's own limits apply
                                            (:class:`~aclm_planner.glide.model.GlideModel`)
``planning_sink_margin``          no        fraction added to every modelled sink rate for
                                            planning (default 0): plans then assume a glide
                                            that much steeper than the model, so a guidance
                                            that can only bleed energy (fly faster, up to
                                            v_FE) arrives on profile instead of short;
                                            below MAX_PLANNING_SINK_MARGIN (0.5)
``glide_points``                  no        measured straight glides that replace the parabolic
                                            polar: list of ``{airspeed_kt, gamma_air_deg}``
                                            (air-referenced, positive down), at least 2,
                                            interpolated linearly in airspeed; other keys in
                                            a point (sink_fpm, alt_ft...) are kept as notes only
================================  ========  ==================================================

When ``glide_points`` is given, the straight air-referenced angle comes from it and the
polar (``cd0``, ``k_induced``) is used only for the extra induced drag of a banked turn.
Unknown keys are rejected so that a typo cannot silently fall back to a default.

>>> af = load_airframe("c182_paper")
>>> round(af.v_ref_kt, 1), round(af.max_lift_to_drag, 2)
(90.0, 13.96)
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from aclm_msgs_json.error_codes import AclmError
from aclm_planner.units import FT_TO_M, G0_MS2, KT_TO_MS, isa_density_kg_m3

__all__ = ["Airframe", "AirframeError", "load_airframe", "available_airframes", "AIRFRAME_DIR",
           "MAX_PLANNING_SINK_MARGIN"]

#: Planning sink margins are below this (a fraction of the sink). Half as much sink again is what
#: a glide in JSBSim's moderate turbulence has cost at its worst (docs/benchmarks/flyable/README.md:
#: measured excess up to +55 % over a flight), and full flaps at 95 KCAS steepen the C182's glide by
#: about as much, so a plan made with it can still be flown down in smooth air.
MAX_PLANNING_SINK_MARGIN = 0.5

AIRFRAME_DIR = Path(__file__).resolve().parents[1] / "data" / "airframes"

_REQUIRED = ("name", "description", "provenance", "mass_kg", "wing_area_m2", "cd0", "k_induced",
             "v_bg_kt", "v_fe_kt", "turn_radius_ft", "bank_limit_deg", "gamma_turn_nominal_deg")
_OPTIONAL = ("v_ref_kt", "density_altitude_ft", "max_wind_kt", "planning_sink_margin", "glide_points")


class AirframeError(AclmError):
    """An airframe file is missing, unreadable or physically inconsistent."""


@dataclass(frozen=True)
class Airframe:
    """Engine-out glide parameters of one aircraft (see the module docstring for the keys)."""

    name: str
    description: str
    provenance: str
    mass_kg: float
    wing_area_m2: float
    cd0: float
    k_induced: float
    v_bg_kt: float
    v_fe_kt: float
    turn_radius_ft: float
    bank_limit_deg: float
    gamma_turn_nominal_deg: float
    v_ref_kt: float = float("nan")
    density_altitude_ft: float = 0.0
    max_wind_kt: float | None = None
    planning_sink_margin: float = 0.0
    glide_points: tuple[tuple[float, float], ...] = field(default=())
    source: str = ""

    def __post_init__(self) -> None:
        if math.isnan(self.v_ref_kt):
            object.__setattr__(self, "v_ref_kt", 0.5 * (self.v_bg_kt + self.v_fe_kt))
        positive = ("mass_kg", "wing_area_m2", "cd0", "k_induced", "v_bg_kt", "v_fe_kt", "v_ref_kt",
                    "turn_radius_ft", "bank_limit_deg", "gamma_turn_nominal_deg")
        for key in positive:
            value = getattr(self, key)
            if not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise AirframeError(f"airframe {self.name!r}: {key} must be a positive number, got {value!r}")
        if not self.v_bg_kt <= self.v_ref_kt <= self.v_fe_kt:
            raise AirframeError(f"airframe {self.name!r}: need v_bg <= v_ref <= v_FE, got "
                                f"{self.v_bg_kt}/{self.v_ref_kt}/{self.v_fe_kt} kt")
        if not (math.isfinite(self.planning_sink_margin)
                and 0.0 <= self.planning_sink_margin < MAX_PLANNING_SINK_MARGIN):
            raise AirframeError(f"airframe {self.name!r}: planning_sink_margin {self.planning_sink_margin} "
                                f"not in [0, {MAX_PLANNING_SINK_MARGIN:g})")
        if not 0 < self.bank_limit_deg < 80:
            raise AirframeError(f"airframe {self.name!r}: bank_limit_deg {self.bank_limit_deg} not in (0, 80)")
        if self.max_wind_kt is not None and not 0 <= self.max_wind_kt < self.v_bg_kt:
            raise AirframeError(f"airframe {self.name!r}: max_wind_kt {self.max_wind_kt} not in [0, v_bg)")
        isa_density_kg_m3(self.density_altitude_ft)  # validates the range
        points = tuple(sorted((float(v), float(g)) for v, g in self.glide_points))
        if points and (len(points) < 2 or any(not (0 < g < 30) for _, g in points)
                       or len({v for v, _ in points}) != len(points)):
            raise AirframeError(f"airframe {self.name!r}: glide_points need >= 2 distinct airspeeds "
                                "with 0 < gamma_air_deg < 30")
        object.__setattr__(self, "glide_points", points)

    # -- derived quantities -------------------------------------------------------------------
    @property
    def density_kg_m3(self) -> float:
        """Air density rho (kg/m^3) at which the polar is evaluated."""
        return isa_density_kg_m3(self.density_altitude_ft)

    @property
    def max_lift_to_drag(self) -> float:
        """(L/D)max = 1 / (2 sqrt(C_D0 k)) of the parabolic polar."""
        return 1.0 / (2.0 * math.sqrt(self.cd0 * self.k_induced))

    @property
    def turn_radius_m(self) -> float:
        """Turn radius R in metres."""
        return self.turn_radius_ft * FT_TO_M

    def lift_coefficient(self, airspeed_kt: float, load_factor: float = 1.0) -> float:
        """C_L = 2 n m g / (rho V^2 S) at true airspeed V (kt) and load factor n (cos(gamma) ~ 1)."""
        v_ms = airspeed_kt * KT_TO_MS
        return 2.0 * load_factor * self.mass_kg * G0_MS2 / (self.density_kg_m3 * v_ms * v_ms * self.wing_area_m2)

    def gamma_air_deg(self, airspeed_kt: float, load_factor: float = 1.0, include_margin: bool = True) -> float:
        """Air-referenced glide angle gamma_a (deg, positive down) at airspeed V (kt), load factor n.

        Steady glide: drag balances the weight component along the path, D = W sin(gamma_a),
        and lift L = n W cos(gamma_a) with n = 1/cos(bank). With C_L1 = W/(q S):
        sin(gamma_a) = (C_D0 + k (n C_L1 cos(gamma_a))^2) / C_L1, solved by fixed point.
        With ``glide_points`` the straight angle is interpolated from them and the turn adds
        the polar's induced-drag increment k C_L1 cos^2(gamma_a) (n^2 - 1). The result includes
        ``planning_sink_margin`` (sin(gamma_a) scaled by 1 + margin) unless ``include_margin`` is
        false (the identified polar itself, e.g. to compare with measured glides).
        """
        if airspeed_kt <= 0:
            raise ValueError(f"airspeed must be positive, got {airspeed_kt} kt")
        cl1 = self.lift_coefficient(airspeed_kt)
        sin_straight = None
        if self.glide_points:
            speeds = [v for v, _ in self.glide_points]
            angles = [g for _, g in self.glide_points]
            if not speeds[0] <= airspeed_kt <= speeds[-1]:
                raise ValueError(f"airframe {self.name!r}: {airspeed_kt} kt outside its measured glides "
                                 f"{speeds[0]}..{speeds[-1]} kt")
            sin_straight = math.sin(math.radians(_interp(airspeed_kt, speeds, angles)))
        cos2 = 1.0
        for _ in range(6):  # converges to 1e-12 in 4 steps for glide angles below 15 deg
            if sin_straight is not None:
                sin_gamma = sin_straight + self.k_induced * cl1 * cos2 * (load_factor ** 2 - 1.0)
            else:
                sin_gamma = (self.cd0 + self.k_induced * load_factor ** 2 * cl1 ** 2 * cos2) / cl1
            cos2 = max(0.0, 1.0 - sin_gamma ** 2)
        if include_margin:
            sin_gamma *= 1.0 + self.planning_sink_margin
        if not 0 < sin_gamma < 1:
            raise ValueError(f"airframe {self.name!r}: no steady glide at {airspeed_kt} kt, n={load_factor}")
        return math.degrees(math.asin(sin_gamma))


def _interp(x: float, xs: list[float], ys: list[float]) -> float:
    for (x0, y0), (x1, y1) in zip(zip(xs, ys), zip(xs[1:], ys[1:])):
        if x0 <= x <= x1:
            return y0 + (y1 - y0) * (x - x0) / (x1 - x0)
    raise ValueError(f"{x} outside {xs[0]}..{xs[-1]}")


def available_airframes() -> list[str]:
    """Names of the airframe files shipped with the package."""
    return sorted(p.stem for p in AIRFRAME_DIR.glob("*.yaml"))


def load_airframe(name_or_path: str | Path) -> Airframe:
    """Load an airframe by shipped name (``"c182_paper"``, ``"c182_jsbsim"``) or YAML path.

    Raises
    ------
    AirframeError
        If the file does not exist (the message lists the shipped names), is not valid
        YAML, misses a required key, has an unknown key or inconsistent values.
    """
    text = str(name_or_path)
    path = Path(text) if (text.endswith((".yaml", ".yml")) or "/" in text) else AIRFRAME_DIR / f"{text}.yaml"
    if not path.is_file():
        hint = ""
        if text == "c182_jsbsim":
            hint = (" The JSBSim-identified C182 polar has not been produced yet "
                    "(data/airframes/c182_jsbsim.yaml comes from the simulator's identification).")
        raise AirframeError(f"airframe {text!r} not found at {path}.{hint} "
                            f"Shipped airframes: {', '.join(available_airframes()) or 'none'}")
    try:
        data = yaml.safe_load(path.read_text())
    except yaml.YAMLError as exc:
        raise AirframeError(f"airframe file {path} is not valid YAML: {exc}") from exc
    if not isinstance(data, dict):
        raise AirframeError(f"airframe file {path} must hold a mapping of keys")
    missing = [k for k in _REQUIRED if k not in data]
    unknown = sorted(set(data) - set(_REQUIRED) - set(_OPTIONAL))
    if missing or unknown:
        raise AirframeError(f"airframe file {path}: missing keys {missing}, unknown keys {unknown}")
    kwargs = dict(data)
    for key in _REQUIRED[3:] + _OPTIONAL[:4]:
        if key in kwargs:
            try:
                kwargs[key] = float(kwargs[key])
            except (TypeError, ValueError) as exc:
                raise AirframeError(f"airframe file {path}: {key} must be a number, got {kwargs[key]!r}") from exc
    if "glide_points" in kwargs:
        try:
            kwargs["glide_points"] = tuple((float(p["airspeed_kt"]), float(p["gamma_air_deg"]))
                                           for p in kwargs["glide_points"])
        except (TypeError, KeyError, ValueError) as exc:
            raise AirframeError(f"airframe file {path}: glide_points must be a list of "
                                "{airspeed_kt, gamma_air_deg}") from exc
    return Airframe(**kwargs, source=str(path))
