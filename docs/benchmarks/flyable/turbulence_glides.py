"""Straight engine-out glides of the JSBSim C182 in JSBSim's moderate turbulence: how much more it sinks.

Run: ``.venv/bin/python docs/benchmarks/flyable/turbulence_glides.py`` (about a minute). Each glide:
8000 ft, wings level, heading 090, no wind, the simulator's pitch loop holding 90 KCAS, 30 s settle,
then 240 s measured. Prints per seed the ground glide ratio, the mean vertical wind over the
240 s (JSBSim atmosphere/total-wind-down-fps, + down) and what it is in feet, then the
autocorrelation of the vertical gust in one 600 s glide.
"""
from __future__ import annotations

import statistics

import numpy as np

from aclm_planner.sim.simulator import InitState, Simulator, SimWind

FT_S_PER_KT = 1852.0 / 3600.0 / 0.3048  # ft/s in one kt


def glide(turbulence: str, seed: int, seconds: float = 240.0, alt_ft: float = 8000.0):
    sim = Simulator(SimWind(0.0, 0.0), InitState(38.9, -77.0, alt_ft, 90.0, 90.0), engine_fail_at_s=0.0,
                    terrain_ft=0.0, v_bg_kt=90.0)  # no mission: the loop holds v_bg_kt = 90 KCAS
    sim.fdm.set_turbulence(turbulence, seed=seed)
    sim.step(30.0)
    start, dist_ft, w_down = sim.state(), 0.0, []
    while sim.t_s < 30.0 + seconds and not sim.on_ground:
        st = sim.step(1.0)
        dist_ft += st.ground_speed_kt * FT_S_PER_KT
        w_down.append(sim.fdm["atmosphere/total-wind-down-fps"])
    return dist_ft / (start.alt_ft - sim.state().alt_ft), np.array(w_down)


def main() -> None:
    print("turbulence seed  L/D(ground)  mean w_down ft/s  = ft over 240 s")
    for turbulence, seeds in (("none", (1,)), ("moderate", (1, 2, 3, 4, 5, 6))):
        for seed in seeds:
            ld, w = glide(turbulence, seed)
            print(f"{turbulence:>10} {seed:4d} {ld:12.2f} {w.mean():17.2f} {w.mean() * len(w):15.0f}")
    _, w = glide("moderate", 1, seconds=600.0, alt_ft=14000.0)
    w0 = w - w.mean()
    acf = [float(np.mean(w0[:-lag] * w0[lag:]) / w0.var()) for lag in (1, 5, 10, 20, 40)]
    means = [w[i:i + 60].mean() for i in range(0, len(w) - 60, 60)]
    print(f"vertical gust 1-sigma {w.std():.1f} ft/s; autocorrelation at 1, 5, 10, 20, 40 s: "
          + ", ".join(f"{a:.2f}" for a in acf))
    print("60 s means (ft/s): " + ", ".join(f"{m:+.1f}" for m in means)
          + f"; their spread {statistics.pstdev(means):.1f}")


if __name__ == "__main__":
    main()
