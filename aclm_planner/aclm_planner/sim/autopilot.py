"""Inner-loop autopilot for the engine-out C182: pitch for airspeed, bank hold,
turn coordination. Pure Python, no JSBSim import, so the laws are unit-testable.

Sign conventions are those of the JSBSim ``c182`` model: positive elevator
command is nose down, positive aileron is roll right, positive rudder is nose
left. Angles in radians inside the laws, airspeeds in knots.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

__all__ = ["PitchForAirspeed", "BankHold", "Autopilot"]

G_FPS2 = 32.174


def _clip(x: float, lo: float, hi: float) -> float:
    return lo if x < lo else hi if x > hi else x


@dataclass
class PitchForAirspeed:
    """Hold an airspeed with the elevator (no throttle in a glide).

    Outer loop: airspeed error (kt, positive = too fast) -> pitch attitude
    command ``theta_cmd = theta_ff + kp*e + ki*int(e)``; inner loop: elevator from
    pitch error with pitch-rate damping. The integrator absorbs the trim glide
    attitude; ``theta_ff_rad`` only speeds up the start.
    """

    kp_rad_per_kt: float = 0.012
    ki_rad_per_kt_s: float = 0.0025
    k_theta: float = 2.0
    k_q: float = 0.6
    theta_ff_rad: float = math.radians(-3.0)
    theta_min_rad: float = math.radians(-20.0)
    theta_max_rad: float = math.radians(15.0)
    integ: float = 0.0

    def elevator(self, airspeed_kt: float, cmd_kt: float, theta_rad: float,
                 q_rad_s: float, dt_s: float, q_ref_rad_s: float = 0.0) -> float:
        """Elevator command (normalised, +nose down) for one step.

        ``q_ref_rad_s`` is the body pitch rate of a steady coordinated turn, which
        must not be damped.
        """
        e = airspeed_kt - cmd_kt
        i_lim = math.radians(12.0) / self.ki_rad_per_kt_s
        self.integ = _clip(self.integ + e * dt_s, -i_lim, i_lim)
        theta_cmd = self.theta_ff_rad + self.kp_rad_per_kt * e + self.ki_rad_per_kt_s * self.integ
        theta_cmd = _clip(theta_cmd, self.theta_min_rad, self.theta_max_rad)
        return -(self.k_theta * (theta_cmd - theta_rad) - self.k_q * (q_rad_s - q_ref_rad_s))


@dataclass
class BankHold:
    """Aileron from bank error with roll-rate damping; rudder cancels sideslip."""

    k_phi: float = 1.6
    k_p: float = 0.35
    k_beta: float = 2.0
    k_i: float = 0.5
    integ: float = 0.0

    def aileron(self, phi_cmd_rad: float, phi_rad: float, p_rad_s: float,
                dt_s: float = 0.0) -> float:
        """Aileron command (normalised, +roll right); the integrator trims out
        the model's residual rolling moment so a commanded 0 deg bank is 0 deg."""
        e = phi_cmd_rad - phi_rad
        self.integ = _clip(self.integ + e * dt_s, -0.1 / self.k_i, 0.1 / self.k_i)
        return self.k_phi * e + self.k_i * self.integ - self.k_p * p_rad_s

    def rudder(self, beta_rad: float) -> float:
        """Rudder command (normalised, +nose left for this model) nulling beta."""
        return -self.k_beta * beta_rad


@dataclass
class Autopilot:
    """Both inner loops together: (airspeed cmd, bank cmd) -> surface commands."""

    pitch: PitchForAirspeed
    roll: BankHold

    @classmethod
    def default(cls) -> Autopilot:
        """Gains tuned on the JSBSim c182 in the engine-out glide, 60..110 KCAS."""
        return cls(PitchForAirspeed(), BankHold())

    def surfaces(self, fdm, airspeed_cmd_kt: float, bank_cmd_rad: float,
                 use_tas: bool = False) -> tuple[float, float, float]:
        """(elevator, aileron, rudder) for the current FDM state ``fdm`` (a
        :class:`~aclm_planner.sim.fdm.C182Fdm`)."""
        v = fdm["velocities/vtrue-kts"] if use_tas else fdm["velocities/vc-kts"]
        phi = fdm["attitude/phi-rad"]
        theta = fdm["attitude/theta-rad"]
        v_fps = max(fdm["velocities/vt-fps"], 50.0)
        q_turn = G_FPS2 * math.tan(phi) / v_fps * math.sin(phi) * math.cos(theta)
        el = self.pitch.elevator(v, airspeed_cmd_kt, theta,
                                 fdm["velocities/q-rad_sec"], fdm.dt_s, q_turn)
        ail = self.roll.aileron(bank_cmd_rad, phi, fdm["velocities/p-rad_sec"], fdm.dt_s)
        rud = self.roll.rudder(fdm["aero/beta-rad"])
        return el, ail, rud
