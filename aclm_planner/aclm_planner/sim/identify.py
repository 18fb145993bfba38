"""Identify the engine-out glide polar of the JSBSim ``c182`` model.

Method (a simulated flight test):

1. Start in level cruise at ``alt_ft`` (default 9000 ft MSL, ISA, no wind), fail the
   engine at t = 0 (mixture cut, magnetos off, throttle closed; see
   :mod:`aclm_planner.sim.fdm` for the propeller), hold a calibrated airspeed
   with the pitch-for-airspeed loop and a bank angle with the aileron loop
   (rudder nulls sideslip).
2. After ``settle_s`` average over ``measure_s``: CAS, TAS, sink rate, dynamic
   pressure, altitude, and the TAS rate (holding CAS while descending bleeds TAS).
3. Air-path angle ``gamma = asin(sink / TAS)``; lift and drag from the
   steady-flight balance with the small deceleration term,
   ``L = W cos(gamma) / cos(phi)``, ``D = W sin(gamma) - m dV/dt``;
   ``CL = L / (qbar S)``, ``CD = D / (qbar S)``.
4. Least-squares fit of ``CD = CD0 + k CL^2`` to the wings-level points, then
   predicted vs simulated sink rate for every point, turns included.

Run: ``python -m aclm_planner.sim.identify --out FILE`` (about 10 s of CPU).
"""

from __future__ import annotations

import argparse
import datetime as _dt
import math
import sys
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from aclm_planner.sim.autopilot import Autopilot
from aclm_planner.sim.fdm import C182Fdm
from aclm_planner.units import KT_TO_FT_S

__all__ = ["GlidePoint", "glide_point", "fit_polar", "identify", "main", "polar_sink_fpm",
           "isa_density_slug_ft3"]

G_FPS2 = 32.174
LB_TO_KG = 0.45359237
FT2_TO_M2 = 0.09290304
RHO0_SLUG_FT3 = 0.0023769
SPEEDS_KCAS = (60, 65, 70, 75, 80, 85, 90, 95, 100, 105, 110)
TURN_CASES = ((80, 15.0), (90, 20.0), (90, 30.0), (100, 30.0), (90, 45.0))
#: airspeed range (KCAS) of the points the parabola is fitted to: v_bg..v_FE plus margin.
#: The model's drag is tabulated against alpha, not a parabola in C_L, so a fit over
#: 60..110 kt leaves systematic errors of +-80 ft/min at the ends; fitting the
#: operating range keeps them within about +-20 ft/min there.
FIT_RANGE_KCAS = (75.0, 105.0)
V_FE_KT = 100.0
TURN_RADIUS_FT = 3000.0
BANK_LIMIT_DEG = 30.0


def isa_density_slug_ft3(alt_ft: float) -> float:
    """ISA troposphere density (slug/ft^3) at pressure altitude ``alt_ft``."""
    t = 1.0 - 6.8756e-6 * alt_ft
    return RHO0_SLUG_FT3 * t ** 4.2559


@dataclass(frozen=True)
class GlidePoint:
    """One steady engine-out glide (averages over the measurement window)."""

    cas_cmd_kt: float
    bank_deg: float
    cas_kt: float
    tas_kt: float
    alt_ft: float
    sink_fpm: float
    gamma_deg: float
    cl: float
    cd: float
    cas_std_kt: float


def glide_point(cas_kt: float, bank_deg: float = 0.0, alt_ft: float = 9000.0,
                settle_s: float = 70.0, measure_s: float = 40.0) -> GlidePoint:
    """Fly one steady glide on the JSBSim c182 and reduce it to (CL, CD)."""
    fdm = C182Fdm(38.9, -77.0, alt_ft, 0.0, cas_kt, gamma_deg=5.0)
    fdm.fail_engine()
    ap = Autopilot.default()
    phi_cmd = math.radians(bank_deg)
    rows = []
    while fdm.fdm.get_sim_time() < settle_s + measure_s:
        # roll in gently over the first 10 s
        phi = phi_cmd * min(1.0, fdm.fdm.get_sim_time() / 10.0)
        fdm.set_controls(*ap.surfaces(fdm, cas_kt, phi))
        fdm.run()
        if fdm.fdm.get_sim_time() >= settle_s:
            rows.append((fdm.fdm.get_sim_time(), fdm["velocities/vc-kts"],
                         fdm["velocities/vt-fps"], -fdm["velocities/h-dot-fps"],
                         fdm["aero/qbar-psf"], fdm["position/h-sl-ft"]))
    a = np.asarray(rows)
    t, cas, vt, sink, qbar, h = a.T
    dvdt = np.polyfit(t, vt, 1)[0]
    w_lb = fdm["inertia/weight-lbs"]
    s_ft2 = fdm["metrics/Sw-sqft"]
    gam = np.arcsin(np.mean(sink) / np.mean(vt))
    q = float(np.mean(qbar))
    lift = w_lb * math.cos(gam) / math.cos(math.radians(bank_deg))
    drag = w_lb * math.sin(gam) - w_lb / G_FPS2 * dvdt
    return GlidePoint(cas_cmd_kt=float(cas_kt), bank_deg=float(bank_deg),
                      cas_kt=float(np.mean(cas)), tas_kt=float(np.mean(vt)) / KT_TO_FT_S,
                      alt_ft=float(np.mean(h)), sink_fpm=float(np.mean(sink)) * 60.0,
                      gamma_deg=math.degrees(gam), cl=lift / (q * s_ft2),
                      cd=drag / (q * s_ft2), cas_std_kt=float(np.std(cas)))


def fit_polar(points: list[GlidePoint]) -> tuple[float, float]:
    """Least-squares ``(CD0, k)`` of ``CD = CD0 + k CL^2``."""
    cl2 = np.array([p.cl ** 2 for p in points])
    cd = np.array([p.cd for p in points])
    a = np.column_stack([np.ones_like(cl2), cl2])
    (cd0, k), *_ = np.linalg.lstsq(a, cd, rcond=None)
    return float(cd0), float(k)


def polar_sink_fpm(cd0: float, k: float, w_lb: float, s_ft2: float, tas_kt: float,
                   alt_ft: float, bank_deg: float = 0.0) -> tuple[float, float]:
    """Sink rate (ft/min) and air-path angle (deg) predicted by the polar for a
    steady glide at ``tas_kt`` (ISA, pressure altitude ``alt_ft``, bank ``bank_deg``)."""
    v = tas_kt * KT_TO_FT_S
    q = 0.5 * isa_density_slug_ft3(alt_ft) * v * v
    n = 1.0 / math.cos(math.radians(bank_deg))
    gam = 0.0
    for _ in range(20):  # fixed point: L = n W cos(gamma)
        cl = n * w_lb * math.cos(gam) / (q * s_ft2)
        gam = math.asin(min(1.0, (cd0 + k * cl * cl) * q * s_ft2 / w_lb))
    return v * math.sin(gam) * 60.0, math.degrees(gam)


def identify(speeds=SPEEDS_KCAS, turns=TURN_CASES, alt_ft: float = 9000.0) -> dict:
    """Run the glides, fit the polar, return a dict ready for the airframe YAML."""
    straight = [glide_point(v, 0.0, alt_ft) for v in speeds]
    turning = [glide_point(v, b, alt_ft) for v, b in turns]
    cd0, k = fit_polar([p for p in straight
                        if FIT_RANGE_KCAS[0] <= p.cas_cmd_kt <= FIT_RANGE_KCAS[1]])
    probe = C182Fdm(38.9, -77.0, alt_ft, 0.0, 90.0)
    w_lb, s_ft2 = probe["inertia/weight-lbs"], probe["metrics/Sw-sqft"]
    ld_max = 1.0 / (2.0 * math.sqrt(cd0 * k))
    cl_star = math.sqrt(cd0 / k)
    v_bg_eas_kt = math.sqrt(2.0 * w_lb / (RHO0_SLUG_FT3 * s_ft2 * cl_star)) / KT_TO_FT_S
    samples = []
    for p in straight + turning:
        pred, gpred = polar_sink_fpm(cd0, k, w_lb, s_ft2, p.tas_kt, p.alt_ft, p.bank_deg)
        d = asdict(p)
        d["sink_pred_fpm"] = pred
        d["sink_resid_fpm"] = p.sink_fpm - pred
        d["gamma_pred_deg"] = gpred
        samples.append(d)
    return {"cd0": cd0, "k_induced": k, "ld_max": ld_max, "cl_star": cl_star,
            "v_bg_eas_kt": v_bg_eas_kt, "weight_lb": w_lb, "wing_area_ft2": s_ft2,
            "samples": samples}


def airframe_dict(res: dict, date: str) -> dict:
    """Airframe file content (format of :mod:`aclm_planner.glide.aircraft`) from ``identify``.

    Speeds are equivalent airspeeds (= calibrated at these speeds), which is true
    airspeed at ``density_altitude_ft: 0``; the simulator holds CAS, so the
    air-path angle the planner assumes holds at every altitude.
    """
    straight = [s for s in res["samples"] if s["bank_deg"] == 0.0]
    turns = [s for s in res["samples"] if s["bank_deg"] != 0.0]
    v_bg = round(res["v_bg_eas_kt"], 1)
    v_ref = 0.5 * (v_bg + V_FE_KT)
    mass_kg = res["weight_lb"] * LB_TO_KG
    s_m2 = res["wing_area_ft2"] * FT2_TO_M2
    # nominal turn angle: straight measured angle at v_ref plus the polar's extra
    # induced drag at the bank of an R turn in still air (sea level, TAS = EAS)
    v_fps = v_ref * KT_TO_FT_S
    n = 1.0 / math.cos(math.atan(v_fps ** 2 / (G_FPS2 * TURN_RADIUS_FT)))
    g_ref = float(np.interp(v_ref, [s["cas_kt"] for s in straight],
                            [s["gamma_deg"] for s in straight]))
    cl1 = res["weight_lb"] / (0.5 * RHO0_SLUG_FT3 * v_fps ** 2 * res["wing_area_ft2"])
    g_turn = math.degrees(math.asin(math.sin(math.radians(g_ref))
                                    + res["k_induced"] * cl1 * (n * n - 1.0)))
    fit_res = [s["sink_resid_fpm"] for s in straight
               if FIT_RANGE_KCAS[0] <= s["cas_cmd_kt"] <= FIT_RANGE_KCAS[1]]
    turn_res = [s["sink_resid_fpm"] for s in turns]
    return {
        "name": "c182_jsbsim",
        "description": (
            "Cessna 182 engine-out glide of the jsbsim package's c182 model (the aircraft the "
            "ACLM simulator and demo fly), identified by simulated steady glides. Gross weight "
            f"{res['weight_lb']:.0f} lb as loaded by the model. Steeper than c182_paper: "
            f"(L/D)max {res['ld_max']:.2f} against 13.96."),
        "provenance": (
            f"aclm_planner.sim.identify, jsbsim {_jsbsim_version()}, {date}. Engine failed by "
            "mixture cut + magnetos off + throttle 0; the model's propeller cannot windmill "
            "(C_POWER >= 0 in prop_81in2v.xml), it stops within ~10 s and adds no drag, so no "
            "propeller drag is in these numbers. Steady wings-level glides holding each KCAS "
            "(pitch for airspeed), start 9000 ft ISA no wind, 70 s settle, 40 s average; "
            "CL = W cos(gamma)/(qbar S), CD = (W sin(gamma) - m dV/dt)/(qbar S); least squares "
            f"CD = CD0 + k CL^2 over {FIT_RANGE_KCAS[0]:.0f}..{FIT_RANGE_KCAS[1]:.0f} KCAS: "
            f"sink residuals {min(fit_res):+.0f}..{max(fit_res):+.0f} ft/min there, "
            f"banked turns (15..45 deg) {min(turn_res):+.0f}..{max(turn_res):+.0f} ft/min. "
            f"v_bg = EAS at CL* = sqrt(CD0/k) (handbook: 70 KIAS at 3100 lb; {res['weight_lb']:.0f} "
            "lb and the model's alpha-tabulated drag give a faster best glide). v_FE: the model "
            "defines no flap speed limit; 100 kt as in the paper keeps the envelope comparable. "
            "glide_points are the measured straight glides (speeds EAS ~ KCAS, angles "
            "air-referenced) with their sink rates at the recorded altitude."),
        "mass_kg": mass_kg,
        "wing_area_m2": s_m2,
        "cd0": res["cd0"],
        "k_induced": res["k_induced"],
        "v_bg_kt": v_bg,
        "v_fe_kt": V_FE_KT,
        "v_ref_kt": v_ref,
        "turn_radius_ft": TURN_RADIUS_FT,
        "bank_limit_deg": BANK_LIMIT_DEG,
        "gamma_turn_nominal_deg": g_turn,
        "density_altitude_ft": 0.0,
        "glide_points": [
            {"airspeed_kt": s["cas_kt"], "gamma_air_deg": s["gamma_deg"],
             "sink_fpm": s["sink_fpm"], "tas_kt": s["tas_kt"], "alt_ft": s["alt_ft"],
             "sink_polar_fpm": s["sink_pred_fpm"]}
            for s in straight],
    }


def _jsbsim_version() -> str:
    import jsbsim

    return str(jsbsim.__version__)


def main(argv: list[str] | None = None) -> int:
    """CLI: identify and print (or write with ``--out``) the airframe YAML."""
    import yaml

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="write the airframe YAML here (default: stdout)")
    ap.add_argument("--alt-ft", type=float, default=9000.0)
    args = ap.parse_args(argv)
    res = identify(alt_ft=args.alt_ft)
    date = _dt.datetime.now(_dt.timezone.utc).date().isoformat()
    header = ["# Cessna 182 engine-out, identified from the jsbsim c182 model.",
              "# Generated by: python -m aclm_planner.sim.identify --out <this file>",
              "# Format: see README.md in this folder and aclm_planner.glide.aircraft.",
              "# Banked-turn check (KCAS, bank deg, sink sim / polar ft/min):"]
    for s in res["samples"]:
        if s["bank_deg"]:
            header.append(f"#   {s['cas_kt']:6.1f} {s['bank_deg']:5.1f}  "
                          f"{s['sink_fpm']:7.1f} / {s['sink_pred_fpm']:7.1f}")
    text = "\n".join(header) + "\n" + yaml.safe_dump(
        rounded_floats(airframe_dict(res, date)), sort_keys=False, width=100)
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            fh.write(text)
    else:
        sys.stdout.write(text)
    return 0


def rounded_floats(obj: Any) -> Any:
    """``obj`` (floats, dicts, lists) with every float to 6 significant digits, for an airframe file."""
    if isinstance(obj, float):
        return float(f"{obj:.6g}")
    if isinstance(obj, dict):
        return {k: rounded_floats(v) for k, v in obj.items()}
    if isinstance(obj, list):
        return [rounded_floats(v) for v in obj]
    return obj


if __name__ == "__main__":
    raise SystemExit(main())
