#!/usr/bin/env python3
"""Identify the engine-out glide polar of ArduPlane SITL's ``plane`` model by flight test.

Runs itself inside ``<shared>/ardupilot/private-net`` when not already in a private network
namespace. Method (the same reduction as :mod:`aclm_planner.sim.identify` for the C182):

1. Boot ArduPlane 4.6.2 SITL (``--speedup``, no wind), take off in AUTO and climb in a
   large-radius unlimited loiter (radius ``LOITER_RADIUS_M``, so bank stays under ~6 deg).
   On the way, note climb rate and throttle, cruise throttle, RPM (the "vehicle facts").
2. Fail the engine (``SIM_ENGINE_FAIL 2`` then ``SIM_ENGINE_MUL 0``), set ``THR_MAX 0`` and
   ``TECS_SPDWEIGHT 2`` so TECS flies a glider (pitch holds airspeed, no height priority).
3. For each target airspeed (``AIRSPEED_CRUISE``): settle until the airspeed has held within
   0.5 m/s for 5 simulated s, then record ``MEASURE_S`` simulated seconds of
   GLOBAL_POSITION_INT (velocity NED, altitude) and ATTITUDE (roll) at 10 Hz. Below
   ``FLOOR_M`` the engine is restored and the plane climbs back.
4. No wind, so TAS = |v_NED|; gamma = asin(sink / TAS) from the means; bank = mean |roll|;
   ``L = W cos(gamma) / cos(phi)``, ``D = W sin(gamma) - m dV/dt``; ``CL = L/(q S)``,
   ``CD = D/(q S)`` with ``q = rho TAS^2 / 2``; least squares ``CD = CD0 + k CL^2``.
   rho: both sea-level 1.225 kg/m^3 and ISA at the point's altitude are fitted; the one with the
   smaller sink residuals is kept (it tells which density the SITL's aerodynamics use).

Mass and wing area are the SITL model's own (ArduPilot ``libraries/SITL/SIM_Plane.{h,cpp}``:
``mass = 2.0`` kg for the plain ``plane`` frame, ``coefficient.s = 0.45`` m^2, span 1.88 m).

Usage: ``python scripts/identify_arduplane_glide.py [--speedup 10] [--out FILE] [--facts FILE]``
(about 3-6 wall minutes at speedup 10).
"""
from __future__ import annotations

import argparse
import datetime as _dt
import json
import math
import os
import statistics
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from aclm_planner.mavlink.protocol import MAVLINK
from aclm_planner.sim.identify import rounded_floats
from aclm_planner.sitl.ardupilot import (
    ArduPlaneSitl,
    collect,
    fail_engine,
    get_param,
    restore_engine,
    set_message_interval,
    set_params,
    takeoff_to_loiter,
    wait_message,
    wait_ready,
)
from aclm_planner.sitl.private_net import PRIVATE_NET_MARKER, in_private_net, private_net_script

REPO = Path(__file__).resolve().parents[1]
OUT_DEFAULT = REPO / "aclm_planner" / "aclm_planner" / "data" / "airframes" / "arduplane_sitl.yaml"
HOME = (38.8512, -77.0402, 5.0, 0.0)
MASS_KG = 2.0  # SIM_Plane.cpp: mass = 2.0 for the "plane" frame
WING_AREA_M2 = 0.45  # SIM_Plane.h: coefficient.s
G0 = 9.80665
RHO0 = 1.225
MS_TO_KT = 1.0 / 0.514444
M_TO_FT = 1.0 / 0.3048
TOP_M = 900.0  # loiter height above home for the glides
FLOOR_M = 150.0  # climb back before a point would start below this height
LOITER_RADIUS_M = 300.0
SPEEDS_MS = (8.0, 9.0, 10.0, 11.0, 12.0, 13.0, 14.0)
SETTLE_MIN_S = 12.0  # simulated s at a new airspeed target before the hold test starts
HOLD_S = 5.0
MEASURE_S = 20.0
#: planning envelope (m/s): v_FE is not a flap limit here, it is the fastest glide ArduPlane holds
#: with plane.parm's PTCH_LIM_MIN_DEG -20 (targets of 15 and 16 m/s both end near 14.4 m/s IAS)
V_FE_MS = 14.0
#: ArduPlane defaults in plane.parm: ROLL_LIMIT_DEG 65, WP_LOITER_RAD 80 m
BANK_LIMIT_DEG = 65.0
TURN_RADIUS_M = 80.0


def log(text: str) -> None:
    print(f"[identify {time.strftime('%H:%M:%S')}] {text}", flush=True)


def isa_density(alt_m: float) -> float:
    return RHO0 * (1.0 - 2.25577e-5 * alt_m) ** 4.2559


class Recorder:
    """Telemetry of the control link in simulated time (GLOBAL_POSITION_INT.time_boot_ms)."""

    def __init__(self, conn: Any) -> None:
        self.conn = conn
        self.roll_rad = 0.0
        self.airspeed_ms = 0.0
        self.throttle_pct = 0.0
        self.wall_per_sim: list[tuple[float, float]] = []

    def samples(self, sim_s: float) -> list[dict]:
        """GLOBAL_POSITION_INT samples for ``sim_s`` simulated seconds, with the last roll/airspeed."""
        rows: list[dict] = []
        t_end: float | None = None
        deadline = time.monotonic() + 60.0 + 3.0 * sim_s
        while time.monotonic() < deadline:
            msg = self.conn.recv_match(type=["GLOBAL_POSITION_INT", "ATTITUDE", "VFR_HUD"], blocking=True,
                                       timeout=0.5)
            if msg is None:
                continue
            kind = msg.get_type()
            if kind == "ATTITUDE":
                self.roll_rad = float(msg.roll)
            elif kind == "VFR_HUD":
                self.airspeed_ms, self.throttle_pct = float(msg.airspeed), float(msg.throttle)
            else:
                t = msg.time_boot_ms / 1000.0
                self.wall_per_sim.append((time.monotonic(), t))
                t_end = t + sim_s if t_end is None else t_end
                rows.append({"t": t, "vn": msg.vx / 100.0, "ve": msg.vy / 100.0, "vd": msg.vz / 100.0,
                             "h": msg.relative_alt / 1000.0, "alt": msg.alt / 1000.0, "roll": self.roll_rad,
                             "ias": self.airspeed_ms, "thr": self.throttle_pct})
                if t >= t_end:
                    return rows
        raise RuntimeError(f"telemetry stopped: {len(rows)} samples in {sim_s} simulated s")


def reduce_point(rows: list[dict], target_ms: float) -> dict:
    t = np.array([r["t"] for r in rows])
    tas = np.array([math.sqrt(r["vn"] ** 2 + r["ve"] ** 2 + r["vd"] ** 2) for r in rows])
    sink = np.array([r["vd"] for r in rows])
    bank = float(np.mean([abs(r["roll"]) for r in rows]))
    dvdt = float(np.polyfit(t, tas, 1)[0])
    v, w = float(np.mean(tas)), float(np.mean(sink))
    gamma = math.asin(min(1.0, w / v))
    return {"target_ms": target_ms, "tas_ms": v, "tas_std_ms": float(np.std(tas)), "sink_ms": w,
            "ias_ms": float(np.mean([r["ias"] for r in rows])), "gamma_deg": math.degrees(gamma),
            "bank_deg": math.degrees(bank), "dvdt_ms2": dvdt, "alt_m": float(np.mean([r["alt"] for r in rows])),
            "throttle_pct": float(np.mean([r["thr"] for r in rows]))}


def coefficients(p: dict, rho: float) -> tuple[float, float]:
    weight = MASS_KG * G0
    q = 0.5 * rho * p["tas_ms"] ** 2
    gamma, bank = math.radians(p["gamma_deg"]), math.radians(p["bank_deg"])
    lift = weight * math.cos(gamma) / math.cos(bank)
    drag = weight * math.sin(gamma) - MASS_KG * p["dvdt_ms2"]
    return lift / (q * WING_AREA_M2), drag / (q * WING_AREA_M2)


def polar_sink_ms(cd0: float, k: float, tas_ms: float, rho: float, bank_deg: float = 0.0) -> tuple[float, float]:
    """Steady-glide sink (m/s) and air-path angle (deg) of the polar at ``tas_ms``."""
    weight = MASS_KG * G0
    q = 0.5 * rho * tas_ms ** 2
    n = 1.0 / math.cos(math.radians(bank_deg))
    gamma = 0.0
    for _ in range(50):  # fixed point of L = n W cos(gamma), D = W sin(gamma)
        cl = n * weight * math.cos(gamma) / (q * WING_AREA_M2)
        gamma = math.asin(min(1.0, (cd0 + k * cl * cl) * q * WING_AREA_M2 / weight))
    return tas_ms * math.sin(gamma), math.degrees(gamma)


def fit(points: list[dict], density: str) -> dict:
    rho_of = (lambda p: RHO0) if density == "sea_level" else (lambda p: isa_density(p["alt_m"]))
    cls, cds = zip(*(coefficients(p, rho_of(p)) for p in points))
    a = np.column_stack([np.ones(len(cls)), np.square(cls)])
    (cd0, k), *_ = np.linalg.lstsq(a, np.array(cds), rcond=None)
    resid = []
    for p, cl, cd in zip(points, cls, cds):
        pred, gpred = polar_sink_ms(float(cd0), float(k), p["tas_ms"], rho_of(p), p["bank_deg"])
        resid.append({"cl": cl, "cd": cd, "sink_pred_ms": pred, "gamma_pred_deg": gpred,
                      "sink_resid_ms": p["sink_ms"] - pred})
    rms = math.sqrt(statistics.fmean(r["sink_resid_ms"] ** 2 for r in resid))
    return {"density": density, "cd0": float(cd0), "k": float(k), "rms_ms": rms, "per_point": resid}


class Flight:
    """The glide test flight on one SITL."""

    def __init__(self, sitl: ArduPlaneSitl) -> None:
        self.sitl = sitl
        self.conn = sitl.conn
        self.rec = Recorder(self.conn)
        self.facts: dict[str, Any] = {"speedup": sitl.speedup}

    def run(self, speeds: tuple[float, ...]) -> list[dict]:
        conn = self.conn
        wall0 = time.monotonic()
        wait_ready(conn, timeout_s=90.0)
        log(f"ready after {time.monotonic() - wall0:.1f} wall s")
        for name, hz in (("GLOBAL_POSITION_INT", 10), ("ATTITUDE", 10), ("VFR_HUD", 10), ("RPM", 10),
                         ("SYS_STATUS", 2), ("ESC_TELEMETRY_1_TO_4", 2)):
            set_message_interval(conn, getattr(MAVLINK, f"MAVLINK_MSG_ID_{name}"), hz)
        set_params(conn, {"AIRSPEED_MIN": min(speeds) - 1.0})
        takeoff_to_loiter(conn, TOP_M, loiter_radius_m=LOITER_RADIUS_M, timeout_s=900.0 / self.sitl.speedup + 120)
        log(f"at {TOP_M:.0f} m after {time.monotonic() - wall0:.1f} wall s")
        self._cruise_facts()
        self._failure_facts()
        self._glider_mode()
        points = []
        for v in speeds:
            points.append(self._glide_point(v))
            p = points[-1]
            log(f"{v:5.1f} m/s: TAS {p['tas_ms']:.2f} (std {p['tas_std_ms']:.2f}) sink {p['sink_ms']:.2f} m/s, "
                f"gamma {p['gamma_deg']:.2f} deg, bank {p['bank_deg']:.1f}, dV/dt {p['dvdt_ms2']:+.3f}, "
                f"alt {p['alt_m']:.0f} m")
        if "climb_full_throttle" not in self.facts:
            self._reclimb()  # once at least, for the climb figures
        (w0, s0), (w1, s1) = self.rec.wall_per_sim[0], self.rec.wall_per_sim[-1]
        self.facts["achieved_speedup"] = (s1 - s0) / (w1 - w0)
        self.facts["wall_s"] = time.monotonic() - wall0
        return points

    def _cruise_facts(self) -> None:
        rows = self.rec.samples(20.0)
        rpm = [m.rpm1 for _, m in collect(self.conn, 1.0, ["RPM"])]
        self.facts["cruise_level"] = {
            "throttle_pct": statistics.fmean(r["thr"] for r in rows),
            "ias_ms": statistics.fmean(r["ias"] for r in rows),
            "climb_ms": statistics.fmean(-r["vd"] for r in rows),
            "rpm": statistics.fmean(rpm) if rpm else None}

    def _failure_facts(self) -> None:
        conn = self.conn
        before = collect(conn, 2.0, ["RPM", "SYS_STATUS", "ESC_TELEMETRY_1_TO_4", "EFI_STATUS", "VFR_HUD"])
        t_fail = time.monotonic()
        fail_engine(conn)
        after = collect(conn, 20.0 / self.sitl.speedup + 2.0,
                        ["RPM", "SYS_STATUS", "ESC_TELEMETRY_1_TO_4", "EFI_STATUS", "VFR_HUD"])

        def summary(msgs: list[tuple[float, Any]]) -> dict:
            out: dict[str, Any] = {}
            for t, m in msgs:
                kind = m.get_type()
                entry = out.setdefault(kind, {"count": 0})
                entry["count"] += 1
                if kind == "RPM":
                    entry.setdefault("rpm1", []).append(round(float(m.rpm1)))
                elif kind == "VFR_HUD":
                    entry.setdefault("throttle", []).append(int(m.throttle))
                elif kind == "ESC_TELEMETRY_1_TO_4":
                    entry.setdefault("rpm", []).append(list(m.rpm))
                elif kind == "SYS_STATUS":
                    entry["health_last"] = int(m.onboard_control_sensors_health)
                    entry["enabled_last"] = int(m.onboard_control_sensors_enabled)
                    entry["current_cA_last"] = int(m.current_battery)
            return out

        zero_rpm = [t - t_fail for t, m in after if m.get_type() == "RPM" and m.rpm1 < 1.0]
        self.facts["failure"] = {"before": summary(before), "after": summary(after),
                                 "rpm_zero_after_wall_s": zero_rpm[0] if zero_rpm else None}

    def _glider_mode(self) -> None:
        # TECS_SINK_MAX (5 m/s by default) would cap the descent below the sink of the fast glides
        set_params(self.conn, {"THR_MAX": 0, "TECS_SPDWEIGHT": 2.0, "TECS_SINK_MAX": 15.0})

    def _reclimb(self) -> None:
        log("climbing back")
        restore_engine(self.conn)
        set_params(self.conn, {"THR_MAX": 100, "TECS_SPDWEIGHT": 1.0, "AIRSPEED_CRUISE": 22.0})
        if "climb_full_throttle" not in self.facts:
            self.rec.samples(10.0)  # transition from the glide
            rows = self.rec.samples(20.0)
            self.facts["climb_full_throttle"] = {
                "throttle_pct": statistics.fmean(r["thr"] for r in rows),
                "ias_ms": statistics.fmean(r["ias"] for r in rows),
                "climb_ms": statistics.fmean(-r["vd"] for r in rows), "height_m": rows[-1]["h"]}
        wait_message(self.conn, "GLOBAL_POSITION_INT", timeout_s=900.0 / self.sitl.speedup + 120,
                     condition=lambda m: m.relative_alt / 1000.0 >= TOP_M - 5.0)
        fail_engine(self.conn)
        self._glider_mode()

    def _glide_point(self, v: float) -> dict:
        if self.rec.samples(0.1)[-1]["h"] < FLOOR_M + 60.0 * max(1.0, v - 8.0):
            self._reclimb()
        set_params(self.conn, {"AIRSPEED_CRUISE": v})
        self.rec.samples(SETTLE_MIN_S)
        held = 0.0
        deadline_sim = 120.0
        waited = 0.0
        while held < HOLD_S:
            rows = self.rec.samples(1.0)
            waited += 1.0
            ok = all(abs(math.sqrt(r["vn"] ** 2 + r["ve"] ** 2 + r["vd"] ** 2) - v) < 1.0
                     and abs(r["ias"] - v) < 0.5 for r in rows)
            held = held + 1.0 if ok else 0.0
            if waited > deadline_sim:
                raise RuntimeError(f"airspeed {v} m/s not held within {deadline_sim} simulated s "
                                   f"(last IAS {rows[-1]['ias']:.2f})")
        return reduce_point(self.rec.samples(MEASURE_S), v)


def airframe(points: list[dict], best: dict, other: dict, facts: dict, date: str) -> dict:
    cd0, k = best["cd0"], best["k"]
    rho = RHO0
    weight = MASS_KG * G0
    cl_star = math.sqrt(cd0 / k)
    v_bg_polar = math.sqrt(2.0 * weight / (rho * WING_AREA_M2 * cl_star))
    ld_max = 1.0 / (2.0 * math.sqrt(cd0 * k))
    # the planner needs angles inside the measured glides
    eas = [p["tas_ms"] * math.sqrt((isa_density(p["alt_m"]) if best["density"] == "isa" else RHO0) / RHO0)
           for p in points]
    v_bg = max(v_bg_polar, min(eas))
    v_ref = 0.5 * (v_bg + V_FE_MS)
    bank_ref = math.atan(v_ref ** 2 / (G0 * TURN_RADIUS_M))
    n = 1.0 / math.cos(bank_ref)
    gamma_ref = float(np.interp(v_ref, eas, [p["gamma_deg"] for p in points]))
    cl1 = weight / (0.5 * rho * v_ref ** 2 * WING_AREA_M2)
    gamma_turn = math.degrees(math.asin(math.sin(math.radians(gamma_ref)) + k * cl1 * (n * n - 1.0)))
    res = [r["sink_resid_ms"] for r in best["per_point"]]
    rel = [r["sink_resid_ms"] / p["sink_ms"] for r, p in zip(best["per_point"], points)]
    return {
        "name": "arduplane_sitl",
        "description": (
            "ArduPlane 4.6.2 SITL 'plane' model (ArduPilot's built-in generic 2 kg, 0.45 m^2 airframe with "
            "last_letter skywalker_2013 coefficients), engine-out glide identified by flight test in the SITL. "
            f"A draggy model: (L/D)max {ld_max:.2f} at {v_bg_polar:.1f} m/s EAS, and at its 22 m/s cruise speed the "
            "engine-out glide is about 40 deg steep, so only slow glides are usable."),
        "provenance": (
            f"scripts/identify_arduplane_glide.py, {date}, ArduPlane 4.6.2 SITL (git 1ebd4d99) --model plane, "
            f"speedup {facts['speedup']:g}, no wind. Mass 2.0 kg and S 0.45 m^2 from ArduPilot "
            "libraries/SITL/SIM_Plane.cpp (mass = 2.0 for the plain plane frame) and SIM_Plane.h "
            "(coefficient s 0.45, b 1.88). Engine failed by SIM_ENGINE_FAIL 2 then SIM_ENGINE_MUL 0 (no propeller "
            "drag in the model); THR_MAX 0, TECS_SPDWEIGHT 2 and TECS_SINK_MAX 15 so TECS holds each "
            "AIRSPEED_CRUISE by pitch in an "
            f"unlimited loiter of radius {LOITER_RADIUS_M:.0f} m (bank corrected, under 6 deg). Each point: airspeed "
            f"held 0.5 m/s for {HOLD_S:.0f} s, then {MEASURE_S:.0f} simulated s of GLOBAL_POSITION_INT at 10 Hz; "
            "TAS = |v_NED|, gamma = asin(sink/TAS), CL = W cos(gamma)/(cos(phi) q S), CD = (W sin(gamma) - m dV/dt)"
            f"/(q S); least squares CD = CD0 + k CL^2 over {min(SPEEDS_MS):.0f}..{max(SPEEDS_MS):.0f} m/s with "
            f"rho {best['density']} (rms sink residual {best['rms_ms']:.3f} m/s; with rho {other['density']}: "
            f"{other['rms_ms']:.3f} m/s). Sink residuals {min(res):+.3f}..{max(res):+.3f} m/s "
            f"({100 * min(rel):+.1f}..{100 * max(rel):+.1f} %). The polar's best glide (CL* = sqrt(CD0/k)) is "
            f"{v_bg_polar:.2f} m/s EAS, slower than ArduPlane holds (a 7 m/s AIRSPEED_CRUISE with AIRSPEED_MIN 7 "
            f"ended near 8.2 m/s IAS; plane.parm has AIRSPEED_MIN 10), so v_bg is the slowest measured glide, "
            f"{v_bg:.2f} m/s EAS (8 m/s IAS; about 0.5 deg steeper than the optimum). v_FE: no flaps in the "
            f"model; {V_FE_MS:.0f} m/s is about the fastest glide ArduPlane holds with PTCH_LIM_MIN_DEG -20 "
            "(15 and 16 m/s targets end near 14.4 m/s IAS). R = WP_LOITER_RAD 80 m, "
            "bank limit = ROLL_LIMIT_DEG 65 (plane.parm). glide_points are the measured glides: airspeed_kt is "
            "the equivalent airspeed (TAS scaled to the fitted density; = TAS at density_altitude_ft 0), tas_ms and "
            "alt_m as flown; ArduPlane's reported airspeed (ias_ms) reads about 3 % under that EAS."),
        "mass_kg": MASS_KG,
        "wing_area_m2": WING_AREA_M2,
        "cd0": cd0,
        "k_induced": k,
        "v_bg_kt": v_bg * MS_TO_KT,
        "v_fe_kt": V_FE_MS * MS_TO_KT,
        "v_ref_kt": v_ref * MS_TO_KT,
        "turn_radius_ft": TURN_RADIUS_M * M_TO_FT,
        "bank_limit_deg": BANK_LIMIT_DEG,
        "gamma_turn_nominal_deg": gamma_turn,
        "density_altitude_ft": 0.0,
        "glide_points": [
            {"airspeed_kt": v_eas * MS_TO_KT, "gamma_air_deg": p["gamma_deg"], "tas_ms": p["tas_ms"],
             "sink_fpm": p["sink_ms"] * M_TO_FT * 60.0, "sink_ms": p["sink_ms"], "ias_ms": p["ias_ms"],
             "alt_m": p["alt_m"], "bank_deg": p["bank_deg"], "sink_polar_ms": r["sink_pred_ms"]}
            for p, r, v_eas in zip(points, best["per_point"], eas)],
    }


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speedup", type=float, default=10.0)
    ap.add_argument("--out", type=Path, default=OUT_DEFAULT, help="airframe YAML to write")
    ap.add_argument("--facts", type=Path, default=None, help="also write the measured facts and points (JSON)")
    ap.add_argument("--speeds", type=str, default=",".join(f"{v:g}" for v in SPEEDS_MS))
    args = ap.parse_args(argv)
    if not in_private_net():
        script = private_net_script()
        log(f"re-running inside {script}")
        os.execve(str(script), [str(script), sys.executable, str(Path(__file__).resolve()),
                                *(argv if argv is not None else sys.argv[1:])],
                  {**os.environ, PRIVATE_NET_MARKER: "1"})
    import yaml

    speeds = tuple(float(s) for s in args.speeds.split(","))
    with ArduPlaneSitl(home=HOME, speedup=args.speedup, params={"RPM1_TYPE": 10, "ARMING_CHECK": 0}) as sitl:
        flight = Flight(sitl)
        try:
            points = flight.run(speeds)
            flight.facts["params"] = {n: get_param(sitl.conn, n) for n in
                                      ("ROLL_LIMIT_DEG", "WP_LOITER_RAD", "AIRSPEED_MIN", "AIRSPEED_MAX",
                                       "TECS_SINK_MAX", "TECS_CLMB_MAX")}
        except Exception:
            log("SITL log tail:\n" + sitl.log_tail())
            raise
    fits = sorted((fit(points, d) for d in ("sea_level", "isa")), key=lambda f: f["rms_ms"])
    best, other = fits
    log(f"fit ({best['density']}): CD0 {best['cd0']:.5f}, k {best['k']:.5f}, rms {best['rms_ms']:.3f} m/s; "
        f"({other['density']}): rms {other['rms_ms']:.3f} m/s")
    date = _dt.datetime.now(_dt.timezone.utc).date().isoformat()
    doc = airframe(points, best, other, flight.facts, date)
    header = ("# ArduPlane SITL 'plane' model, engine-out, identified by flight test in the SITL.\n"
              "# Generated by: python scripts/identify_arduplane_glide.py --out <this file>\n"
              "# Format: see README.md in this folder and aclm_planner.glide.aircraft.\n")
    args.out.write_text(header + yaml.safe_dump(rounded_floats(doc), sort_keys=False, width=100))
    log(f"wrote {args.out}")
    if args.facts:
        args.facts.write_text(json.dumps({"facts": flight.facts, "points": points, "fits": fits}, indent=1))
        log(f"wrote {args.facts}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
