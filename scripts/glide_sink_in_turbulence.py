#!/usr/bin/env python3
"""How much more a glide sinks in JSBSim's moderate turbulence than in smooth air, over windows.

A straight, flaps-up engine-out glide of the JSBSim C182 at a held airspeed (85 KCAS by default;
the guidance's altitude law and flaps are off, so only the pitch-for-airspeed loop acts), 15 kt from
250 deg (row 3's true wind), due north from 9000 ft. After a 30-s settle, the energy height
``h + TAS^2 / 2g`` is sampled every second for ``--duration-s``; the rate it falls at, averaged over
windows of 60 s and 180 s (half-overlapping), is compared with the same glide in smooth air.

This is the sink a planning margin has to hold in row 3 of ``aclm-fly`` (docs/benchmarks/flyable):
its spread over the windows says how much margin a plan needs to survive the turbulence, whatever
the guidance does. Simulated, not measured in the air: it is JSBSim's MIL-F-8785C model.

Usage: ``scripts/glide_sink_in_turbulence.py [--seeds 10] [--duration-s 540] [--kcas 85] [--json OUT]``
"""
from __future__ import annotations

import argparse
import json
import sys

import numpy as np
from tqdm import tqdm

WINDOWS_S = (60, 180)


def energy_loss_fps(turbulence: str, seed: int, kcas: float, duration_s: float, alt_ft: float = 9000.0) -> np.ndarray:
    """Energy-height loss rate (ft/s, + = sinking) of each second of the glide (see the module docstring)."""
    from aclm_planner.sim.guidance import Waypoint
    from aclm_planner.sim.simulator import InitState, Simulator, SimWind
    from aclm_planner.units import G0_MS2, KT_TO_MS, M_TO_FT

    sim = Simulator(SimWind(15.0, 250.0), InitState(38.5, -77.0, alt_ft, 0.0, 100.0), engine_fail_at_s=0.0,
                    terrain_ft=0.0)
    sim.fdm.set_turbulence(turbulence, seed=seed)
    sim.params.update(flap_full_ft=0.0, k_alt_kt_per_ft=0.0)  # no flaps, no altitude law: speed held only
    sim.load_mission([Waypoint(38.5, -77.0, alt_ft, airspeed_kt=kcas), Waypoint(40.0, -77.0, 0.0, course_deg=0.0)])
    sim.step(30.0)
    samples = []
    for _ in range(int(duration_s)):
        st = sim.step(1.0)
        samples.append(st.alt_ft + (st.tas_kt * KT_TO_MS) ** 2 / (2.0 * G0_MS2) * M_TO_FT)
    return -np.diff(np.asarray(samples))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seeds", type=int, default=10, help="turbulence seeds 1..N (default 10)")
    ap.add_argument("--duration-s", type=float, default=540.0, help="sampled glide per seed, s (default 540)")
    ap.add_argument("--kcas", type=float, default=85.0, help="airspeed held, KCAS (default 85)")
    ap.add_argument("--json", default="", help="also write the figures to this file")
    args = ap.parse_args(argv)
    smooth = float(np.mean(energy_loss_fps("none", 1, args.kcas, args.duration_s)))
    rough = [energy_loss_fps("moderate", s, args.kcas, args.duration_s)
             for s in tqdm(range(1, args.seeds + 1), desc="seeds", unit="glide", file=sys.stderr)]
    out = {"kcas": args.kcas, "seeds": args.seeds, "duration_s": args.duration_s, "smooth_sink_fps": smooth,
           "whole_glide_excess": [float(np.mean(r) / smooth - 1.0) for r in rough], "windows": {}}
    print(f"smooth air: {smooth:.2f} ft/s energy-height loss at {args.kcas:g} KCAS")
    for w in WINDOWS_S:
        means = np.concatenate([np.convolve(r, np.ones(w) / w, mode="valid")[:: w // 2] for r in rough])
        excess = means / smooth - 1.0
        fig = {"n": int(excess.size), "median": float(np.median(excess)), "p10": float(np.percentile(excess, 10)),
               "p90": float(np.percentile(excess, 90)), "p98": float(np.percentile(excess, 98)),
               "max": float(excess.max())}
        out["windows"][str(w)] = fig
        print(f"moderate, {w:3d}-s windows ({fig['n']}): excess median {fig['median']:+.2f}, p10 {fig['p10']:+.2f}, "
              f"p90 {fig['p90']:+.2f}, p98 {fig['p98']:+.2f}, max {fig['max']:+.2f}")
    if args.json:
        with open(args.json, "w") as fh:
            json.dump(out, fh, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
