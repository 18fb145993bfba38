"""QGC WPL 110 mission files (the text format of QGroundControl, MAVProxy and Mission Planner).

Format: a first line ``QGC WPL 110``, then one tab-separated line per item::

    INDEX  CURRENT  FRAME  COMMAND  PARAM1  PARAM2  PARAM3  PARAM4  LAT  LON  ALT  AUTOCONTINUE

LAT/LON are WGS84 degrees (7 decimals, exactly the 1e-7 degree integers of
``MISSION_ITEM_INT``), ALT metres in FRAME's reference. The file stores float coordinates,
so integer frames are written as their float counterparts (``MAV_FRAME_GLOBAL_INT`` 5 ->
``MAV_FRAME_GLOBAL`` 0, 6 -> 3, 11 -> 10) and :func:`read_wpl` maps them back by default.
Our own writer, not ``pymavlink.mavwp``, so that no float MISSION_ITEM round trip (and
its lat/lon rounding) sits between the mission and the file.
"""
from __future__ import annotations

from os import PathLike
from pathlib import Path

from aclm_planner.mavlink.mission import MissionItem

__all__ = ["read_wpl", "write_wpl", "wpl_text"]

HEADER = "QGC WPL 110"
_TO_FLOAT_FRAME = {5: 0, 6: 3, 11: 10}
_TO_INT_FRAME = {v: k for k, v in _TO_FLOAT_FRAME.items()}


def _num(value: float) -> str:
    text = f"{value:.8f}".rstrip("0").rstrip(".")
    return text if text not in ("", "-0") else "0"


def wpl_text(items: list[MissionItem]) -> str:
    """QGC WPL 110 text for ``items`` (``seq`` order), ending with a newline."""
    lines = [HEADER]
    for it in items:
        frame = _TO_FLOAT_FRAME.get(it.frame, it.frame)
        lines.append("\t".join([
            str(it.seq), str(it.current), str(frame), str(it.command),
            _num(it.param1), _num(it.param2), _num(it.param3), _num(it.param4),
            f"{it.x / 1e7:.7f}", f"{it.y / 1e7:.7f}", _num(it.z), str(it.autocontinue),
        ]))
    return "\n".join(lines) + "\n"


def write_wpl(items: list[MissionItem], path: str | PathLike) -> Path:
    """Write ``items`` to ``path`` (parent directories created); returns the path."""
    out = Path(path)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(out.suffix + ".tmp")
    tmp.write_text(wpl_text(items), encoding="ascii")
    tmp.replace(out)
    return out


def read_wpl(path: str | PathLike, *, int_frames: bool = True) -> list[MissionItem]:
    """Read a QGC WPL 110 file; ``int_frames`` maps float frames back to the ``*_INT`` ones.

    Raises ``ValueError`` naming the line for a bad header or a malformed line.
    """
    lines = Path(path).read_text(encoding="ascii").splitlines()
    if not lines or lines[0].strip() != HEADER:
        raise ValueError(f"{path}: first line is not {HEADER!r}")
    items = []
    for n, line in enumerate(lines[1:], start=2):
        if not line.strip():
            continue
        f = line.split("\t") if "\t" in line else line.split()
        if len(f) != 12:
            raise ValueError(f"{path}:{n}: expected 12 fields, got {len(f)}")
        try:
            frame = int(f[2])
            items.append(MissionItem(
                seq=int(f[0]), current=int(f[1]),
                frame=_TO_INT_FRAME.get(frame, frame) if int_frames else frame,
                command=int(f[3]), param1=float(f[4]), param2=float(f[5]), param3=float(f[6]),
                param4=float(f[7]), x=int(round(float(f[8]) * 1e7)), y=int(round(float(f[9]) * 1e7)),
                z=float(f[10]), autocontinue=int(float(f[11]))))
        except ValueError as exc:
            raise ValueError(f"{path}:{n}: {exc}") from None
    return items
