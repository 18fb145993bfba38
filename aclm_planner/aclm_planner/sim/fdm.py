"""Thin wrapper around the ``jsbsim`` package's Cessna 182 (``c182``) model.

Everything JSBSim-specific lives here: initial conditions, the engine failure,
the steady wind, control surface commands and the state read-out. Units follow
the rest of ACLM: positions WGS84 degrees, altitude feet MSL, speeds knots,
angles degrees, courses true clockwise from north.

JSBSim facts relied on (checked against the 1.3.3 package):

* Wind: ``atmosphere/wind-north-fps`` / ``atmosphere/wind-east-fps`` are the
  NED components of the air-mass velocity, i.e. the direction the wind blows
  *towards*. A meteorological wind "from 290 at 7 kt" therefore has a velocity
  pointing to 110 deg. :func:`wind_ned_fps` does that conversion.
* Engine failure: mixture cut, magnetos off and throttle closed. The model's
  propeller table ``C_POWER`` is never negative, so the propeller cannot
  windmill: it spins down against engine friction and stops in about 10 s, and
  a stopped propeller produces no force in JSBSim. The engine-out glide is
  therefore a clean-airframe glide with no propeller drag (documented in
  ``c182_jsbsim.yaml``).
* ``velocities/vc-kts`` is calibrated airspeed, ``velocities/vtrue-kts`` true
  airspeed.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import jsbsim

from aclm_planner.units import KT_TO_FT_S

__all__ = ["C182Fdm", "FdmState", "wind_ned_fps", "TURBULENCE_LEVELS"]

#: Turbulence settings of :meth:`C182Fdm.set_turbulence`.
TURBULENCE_LEVELS = ("none", "light", "moderate")

MODEL = "c182"


def wind_ned_fps(speed_kt: float, from_deg: float) -> tuple[float, float]:
    """Air-mass velocity (north_fps, east_fps) of a wind FROM ``from_deg`` (true)."""
    to_rad = math.radians(from_deg + 180.0)
    v = speed_kt * KT_TO_FT_S
    return v * math.cos(to_rad), v * math.sin(to_rad)


@dataclass(frozen=True)
class FdmState:
    """Snapshot of the aircraft state (WGS84 deg, ft MSL, kt, deg, s)."""

    t_s: float
    lat_deg: float
    lon_deg: float
    alt_ft: float
    cas_kt: float
    tas_kt: float
    ground_speed_kt: float
    course_deg: float
    heading_deg: float
    vs_fpm: float
    roll_deg: float
    pitch_deg: float
    beta_deg: float
    engine_running: bool
    agl_ft: float
    #: engine (= propeller, direct drive) speed, rev/min
    engine_rpm: float = 0.0


class C182Fdm:
    """JSBSim ``c182`` instance with ACLM-unit accessors.

    Parameters
    ----------
    lat_deg, lon_deg : float
        Initial position, WGS84 degrees.
    alt_ft : float
        Initial altitude, feet MSL.
    heading_deg : float
        Initial true heading, degrees.
    cas_kt : float
        Initial calibrated airspeed, knots.
    wind_speed_kt, wind_from_deg : float
        Steady wind (meteorological FROM direction, true).
    terrain_ft : float
        Terrain elevation under the aircraft, feet MSL (flat).
    dt_s : float
        JSBSim integration step, seconds (default 1/120).
    """

    def __init__(self, lat_deg: float, lon_deg: float, alt_ft: float,
                 heading_deg: float, cas_kt: float, wind_speed_kt: float = 0.0,
                 wind_from_deg: float = 0.0, terrain_ft: float = 0.0,
                 dt_s: float = 1.0 / 120.0, gamma_deg: float = 0.0) -> None:
        jsbsim.FGJSBBase().debug_lvl = 0
        self.fdm = jsbsim.FGFDMExec(None)
        self.fdm.set_debug_level(0)
        if not self.fdm.load_model(MODEL):
            raise RuntimeError("jsbsim could not load the c182 model")
        self.fdm.set_dt(dt_s)
        f = self.fdm
        f["ic/terrain-elevation-ft"] = terrain_ft
        f["ic/lat-geod-deg"] = lat_deg
        f["ic/long-gc-deg"] = lon_deg
        f["ic/h-sl-ft"] = alt_ft
        f["ic/psi-true-deg"] = heading_deg
        f["ic/vc-kts"] = cas_kt
        f["ic/gamma-deg"] = -gamma_deg
        if not f.run_ic():
            raise RuntimeError("jsbsim run_ic failed")
        if wind_speed_kt > 0.0:
            # start already moving with the air mass: ground velocity = air + wind
            n, e = wind_ned_fps(wind_speed_kt, wind_from_deg)
            vt = f["velocities/vt-fps"]
            hdg, gam = math.radians(heading_deg), math.radians(gamma_deg)
            f["ic/vn-fps"] = vt * math.cos(gam) * math.cos(hdg) + n
            f["ic/ve-fps"] = vt * math.cos(gam) * math.sin(hdg) + e
            f["ic/vd-fps"] = vt * math.sin(gam)
            f["ic/psi-true-deg"] = heading_deg
            self.set_wind(wind_speed_kt, wind_from_deg)
            if not f.run_ic():
                raise RuntimeError("jsbsim run_ic failed")
        self.set_wind(wind_speed_kt, wind_from_deg)
        f["propulsion/set-running"] = -1
        f["fcs/mixture-cmd-norm"] = 1.0
        f["fcs/throttle-cmd-norm"] = 0.6
        self.engine_failed = False

    @property
    def dt_s(self) -> float:
        """Integration step, seconds."""
        return float(self.fdm.get_delta_t())

    def set_wind(self, speed_kt: float, from_deg: float) -> None:
        """Set a steady wind (knots, FROM direction in degrees true)."""
        n, e = wind_ned_fps(speed_kt, from_deg)
        self.fdm["atmosphere/wind-north-fps"] = n
        self.fdm["atmosphere/wind-east-fps"] = e
        self.fdm["atmosphere/wind-down-fps"] = 0.0

    def set_turbulence(self, level: str, seed: int = 0) -> None:
        """JSBSim's MIL-F-8785C (Dryden) turbulence: ``"none"``, ``"light"`` or ``"moderate"``.

        The standard's low-altitude intensities: the wind at 20 ft is 15 kt (light) or 30 kt
        (moderate); above 2000 ft the probability-of-exceedance tables: 10^-2 (light, JSBSim
        severity 3) or 10^-3 (moderate, severity 4). ``seed`` fixes JSBSim's random stream.
        """
        if level not in TURBULENCE_LEVELS:
            raise ValueError(f"turbulence must be one of {TURBULENCE_LEVELS}, got {level!r}")
        if level == "none":
            self.fdm["atmosphere/turb-type"] = 0
            return
        w20_kt, severity = {"light": (15.0, 3), "moderate": (30.0, 4)}[level]
        self.fdm["simulation/randomseed"] = int(seed)
        self.fdm["atmosphere/turb-type"] = 3  # ttMilspec (Dryden spectra)
        self.fdm["atmosphere/turbulence/milspec/windspeed_at_20ft_AGL-fps"] = w20_kt * KT_TO_FT_S
        self.fdm["atmosphere/turbulence/milspec/severity"] = severity

    def fail_engine(self) -> None:
        """Engine failure: mixture cut, magnetos off, throttle closed."""
        f = self.fdm
        f["fcs/mixture-cmd-norm"] = 0.0
        f["propulsion/magneto_cmd"] = 0
        f["fcs/throttle-cmd-norm"] = 0.0
        self.engine_failed = True

    def set_throttle(self, throttle_norm: float) -> None:
        """Throttle command 0..1 (ignored after the failure)."""
        if not self.engine_failed:
            self.fdm["fcs/throttle-cmd-norm"] = min(1.0, max(0.0, throttle_norm))

    def set_controls(self, elevator: float, aileron: float, rudder: float) -> None:
        """Normalised surface commands in [-1, 1] (JSBSim signs: +elevator = nose
        down, +aileron = roll right, +rudder = nose left for this model)."""
        f = self.fdm
        f["fcs/elevator-cmd-norm"] = min(1.0, max(-1.0, elevator))
        f["fcs/aileron-cmd-norm"] = min(1.0, max(-1.0, aileron))
        f["fcs/rudder-cmd-norm"] = min(1.0, max(-1.0, rudder))

    def set_flaps(self, flap_norm: float) -> None:
        """Flap command 0 (up) .. 1 (full, 30 deg in the c182 model)."""
        self.fdm["fcs/flap-cmd-norm"] = min(1.0, max(0.0, flap_norm))

    def run(self) -> None:
        """Advance one integration step (no real-time pacing)."""
        self.fdm.run()

    def __getitem__(self, prop: str) -> float:
        return float(self.fdm[prop])

    def state(self) -> FdmState:
        """Current state in ACLM units."""
        f = self.fdm
        vn = f["velocities/v-north-fps"]
        ve = f["velocities/v-east-fps"]
        gs = math.hypot(vn, ve) / KT_TO_FT_S
        course = math.degrees(math.atan2(ve, vn)) % 360.0
        return FdmState(
            t_s=f.get_sim_time(),
            lat_deg=f["position/lat-geod-deg"],
            lon_deg=f["position/long-gc-deg"],
            alt_ft=f["position/h-sl-ft"],
            cas_kt=f["velocities/vc-kts"],
            tas_kt=f["velocities/vtrue-kts"],
            ground_speed_kt=gs,
            course_deg=course,
            heading_deg=f["attitude/psi-deg"] % 360.0,
            vs_fpm=f["velocities/h-dot-fps"] * 60.0,
            roll_deg=math.degrees(f["attitude/phi-rad"]),
            pitch_deg=math.degrees(f["attitude/theta-rad"]),
            beta_deg=math.degrees(f["aero/beta-rad"]),
            engine_running=bool(f["propulsion/engine/set-running"] > 0.5),
            agl_ft=f["position/h-agl-ft"],
            engine_rpm=f["propulsion/engine/engine-rpm"],
        )
