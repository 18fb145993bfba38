"""The reference code's glide tables, with its interpolation (docs/ALGORITHM.md 2.2-2.3).

Readers for the authors' files (``../shared/ggs_aclm``) and ``ReferenceGlideTables``, a glide
model with the same interface as :class:`aclm_planner.glide.model.GlideModel` whose angles are the
paper's exact data, so the planner can be benchmarked on them:

* ``gamma_straight.dat`` (gamma_bg), ``gamma_straight_100kts.dat`` (gamma_vfe) and
  ``gammaOpt.dat`` (gamma_opt = our gamma_ref): 9 x 9 text tables, row = wind 0..8 m/s,
  column = relative wind beta = 0, 45, ..., 360 deg, values negative = descending.
  Bilinear look-up (``aclm.c: getOptimalGamma``).
* ``viableGammaTurn.bin``: header ``GAMM``, version, nW, nDir, nCase, the three axes and a
  float32 [case, wind, direction] table (``aclm.c: getOptimalGammaTurn``), with the code's
  case rounding (|dchi| < 7.5 deg uses the +15 deg case) and the splitting of turns longer
  than 90.1 deg into 90-deg chunks (``dubins.c: updateOptimalGammaTurn``).

Two reference defects are not reproduced: winds above 8 m/s raise
:class:`~aclm_planner.glide.model.WindOutOfRange` instead of reading past the table, and exactly
8 m/s interpolates on the last row instead of returning NaN. Ground speed, which the
reference never computes, comes from the same wind triangle as ``GlideModel``.
"""
from __future__ import annotations

import struct
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike

from aclm_planner.glide.aircraft import Airframe, load_airframe
from aclm_planner.glide.base import GlideBase, GlideModelError, Wind, WindOutOfRange, as_output, both_scalar
from aclm_planner.units import wrap180, wrap360

__all__ = ["ReferenceGlideTables", "TurnTable", "read_straight_table", "read_turn_table",
           "STRAIGHT_TABLE_FILES", "TURN_TABLE_FILE"]

#: file names of the straight tables, by our speed name
STRAIGHT_TABLE_FILES = {"bg": "gamma_straight.dat", "fe": "gamma_straight_100kts.dat", "ref": "gammaOpt.dat"}
TURN_TABLE_FILE = "viableGammaTurn.bin"
_MAX_WIND_MS = 8.0


def read_straight_table(path: str | Path) -> np.ndarray:
    """Read a 9 x 9 straight-glide table: returns gamma (deg, positive = descending), [wind, beta]."""
    table = np.loadtxt(path)  # splits on any whitespace: tab (gamma_straight*) or space (gammaOpt)
    if table.shape != (9, 9) or not np.all(np.isfinite(table)):
        raise ValueError(f"{path}: expected 9 x 9 finite values, got shape {table.shape}")
    return -table


@dataclass(frozen=True)
class TurnTable:
    """Decoded ``viableGammaTurn.bin``: axes and gamma (deg, positive down) [case, wind, beta']."""

    wind_ms: np.ndarray  # (9,) 0..8 m/s
    beta_deg: np.ndarray  # (24,) -180..165 deg, relative wind at the start of the turn
    dchi_deg: np.ndarray  # (12,) -90..-15, +15..+90 deg course change
    gamma_deg: np.ndarray  # (12, 9, 24)


def read_turn_table(path: str | Path) -> TurnTable:
    """Read ``viableGammaTurn.bin`` (little-endian; layout in shared/ggs_aclm/README.md 7.2)."""
    raw = Path(path).read_bytes()
    if len(raw) < 20 or raw[:4] != b"GAMM":
        raise ValueError(f"{path}: not a GAMM turn table")
    version, n_wind, n_dir, n_case = struct.unpack_from("<4I", raw, 4)
    expected = 20 + 4 * (n_wind + n_dir + n_case + n_wind * n_dir * n_case)
    if version != 1 or len(raw) != expected:
        raise ValueError(f"{path}: version {version}, {len(raw)} bytes, expected version 1 and {expected}")
    values = np.frombuffer(raw, dtype="<f4", offset=20).astype(float)
    wind, values = values[:n_wind], values[n_wind:]
    beta, values = values[:n_dir], values[n_dir:]
    dchi, values = values[:n_case], values[n_case:]
    return TurnTable(wind, beta, dchi, -values.reshape(n_case, n_wind, n_dir))


def _round_half_away(x: np.ndarray) -> np.ndarray:
    return np.sign(x) * np.floor(np.abs(x) + 0.5)


class ReferenceGlideTables(GlideBase):
    """Glide model backed by the reference tables, same interface as ``GlideModel``.

    Parameters
    ----------
    directory : path holding the four reference files
    wind : Wind, at most 8 m/s (15.55 kt)
    airframe : Airframe or name; supplies v_bg, v_FE, v*, R and gamma_T (default c182_paper)
    """

    def __init__(self, directory: str | Path, wind: Wind, airframe: Airframe | str = "c182_paper") -> None:
        self.airframe = airframe if isinstance(airframe, Airframe) else load_airframe(airframe)
        self.wind = wind
        self.directory = Path(directory)
        if wind.speed_ms > _MAX_WIND_MS + 1e-9:
            raise WindOutOfRange(f"wind {wind.speed_kt:.1f} kt ({wind.speed_ms:.2f} m/s) is beyond the reference "
                                 f"tables, which stop at {_MAX_WIND_MS:.0f} m/s (15.55 kt)")
        self.straight = {key: read_straight_table(self.directory / name)
                         for key, name in STRAIGHT_TABLE_FILES.items()}
        self.turn = read_turn_table(self.directory / TURN_TABLE_FILE)
        w = wind.speed_ms
        self._i0 = min(int(np.floor(w)), 7)
        self._tw = w - self._i0
        # turn rows: the code caps i1 at 8; we also cap i0 so that w = 8 does not give 0/0.
        self._ti0 = min(int(np.floor(w)), 7)
        self._ttw = w - self._ti0

    def _straight(self, key: str, course_deg: ArrayLike) -> np.ndarray | float:
        table = self.straight[key]
        beta = wrap360(self.wind.from_deg - np.asarray(course_deg, dtype=float))
        j = np.clip(np.floor(beta / 45.0).astype(int), 0, 7)
        tb = (beta - 45.0 * j) / 45.0
        rows = table[self._i0] + self._tw * (table[self._i0 + 1] - table[self._i0])
        return as_output(rows[j] + tb * (rows[j + 1] - rows[j]), course_deg)

    def gamma_bg_deg(self, course_deg: ArrayLike) -> np.ndarray | float:
        """gamma_bg (deg) from gamma_straight.dat along course(s)."""
        return self._straight("bg", course_deg)

    def gamma_fe_deg(self, course_deg: ArrayLike) -> np.ndarray | float:
        """gamma_vfe (deg) from gamma_straight_100kts.dat along course(s)."""
        return self._straight("fe", course_deg)

    def gamma_ref_deg(self, course_deg: ArrayLike) -> np.ndarray | float:
        """gamma_opt (deg) from gammaOpt.dat along course(s)."""
        return self._straight("ref", course_deg)

    def _turn_chunk(self, start: np.ndarray, dchi: np.ndarray) -> np.ndarray:
        """Code look-up for |dchi| <= 90.1 deg (no chunking)."""
        t = self.turn
        beta = wrap180(self.wind.from_deg - start)
        j0 = np.clip(np.floor((beta + 180.0) / 15.0).astype(int), 0, 23)
        j1 = (j0 + 1) % 24
        ty = np.clip((beta - t.beta_deg[j0]) / 15.0, 0.0, 1.0)
        m = _round_half_away(dchi / 15.0).astype(int)
        case = np.where(m > 0, m + 5, m + 6)
        rows = t.gamma_deg[case, self._ti0, :], t.gamma_deg[case, self._ti0 + 1, :]
        lo = np.take_along_axis(rows[0], j0[..., None], -1)[..., 0] * (1 - ty) + \
            np.take_along_axis(rows[0], j1[..., None], -1)[..., 0] * ty
        hi = np.take_along_axis(rows[1], j0[..., None], -1)[..., 0] * (1 - ty) + \
            np.take_along_axis(rows[1], j1[..., None], -1)[..., 0] * ty
        return lo + self._ttw * (hi - lo)

    def gamma_turn_deg(self, course_start_deg: ArrayLike, dchi_deg: ArrayLike) -> np.ndarray | float:
        """gamma_turn (deg) from viableGammaTurn.bin, with the code's rounding and 90-deg chunking."""
        start = np.asarray(course_start_deg, dtype=float)
        dchi = np.asarray(dchi_deg, dtype=float)
        if np.any(~np.isfinite(start)) or np.any(~np.isfinite(dchi)):
            raise GlideModelError("course and course change must be finite")
        start, dchi = (np.atleast_1d(a).astype(float) for a in np.broadcast_arrays(start, dchi))
        long_turn = np.abs(dchi) > 90.1
        n_full = np.where(long_turn, np.floor(np.abs(dchi) / 90.0), 0.0)
        remainder = np.where(long_turn, np.fmod(dchi, 90.0), dchi)
        sign = np.sign(dchi)
        weighted = np.zeros_like(dchi)
        heading = start.copy()
        for k in range(int(n_full.max(initial=0.0))):
            active = n_full > k
            gamma = self._turn_chunk(heading, np.where(active, 90.0 * sign, 15.0))
            weighted += np.where(active, gamma * 90.0, 0.0)
            heading = np.where(active, heading + 90.0 * sign, heading)
        last = self._turn_chunk(heading, remainder)
        has_rest = ~long_turn | (np.abs(remainder) > 0)
        weighted += np.where(has_rest, last * np.where(long_turn, np.abs(remainder), 1.0), 0.0)
        out = np.where(long_turn, weighted / np.where(long_turn, np.abs(dchi), 1.0), weighted)
        if both_scalar(course_start_deg, dchi_deg):
            return float(out[0])
        return out.reshape(np.broadcast(np.asarray(course_start_deg), np.asarray(dchi_deg)).shape)


GLIDE_CHOICES = ("auto", "polar", "reference")


def glide_factory_for(scenario_name: str, choice: str, airframe: str):
    """The planner's ``glide_factory`` for a glide-model choice, or None for the polar model.

    ``"auto"`` takes the reference tables for the ``ggs-reference`` scenario (the paper's own
    glide data, read from the reference folder) and the airframe's polar otherwise.
    """
    if choice not in GLIDE_CHOICES:
        raise ValueError(f"glide must be one of {GLIDE_CHOICES}, got {choice!r}")
    if choice == "polar" or (choice == "auto" and scenario_name != "ggs-reference"):
        return None
    from aclm_airspace.scenario import reference_dir

    return _ReferenceFactory(str(reference_dir()), airframe)


class _ReferenceFactory:
    """Picklable ``wind -> ReferenceGlideTables`` (benchmark workers are spawned processes)."""

    def __init__(self, directory: str, airframe: str):
        self.directory, self.airframe = directory, airframe

    def __call__(self, wind):
        return ReferenceGlideTables(self.directory, wind, self.airframe)
