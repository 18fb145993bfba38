"""Public ADS-B recordings a scenario can name (``adsb:<file>`` in a manifest), found or fetched.

ACLM ships no ADS-B data. The ``paris`` scenario is built from ``quickstart.json.gz``, three hours
of OpenSky state vectors around Paris that the ``traffic`` package (MIT licence) ships as sample
data in its wheel on PyPI. :func:`find_recording` looks for a file, in order:

1. ``$ACLM_ADSB_DIR`` (default ``<repo>/../shared/adsb``);
2. the download cache ``$ACLM_ADSB_CACHE`` (default ``<airspace cache>/adsb``, see
   :func:`aclm_airspace.scenario.cache_dir`), filled by :func:`fetch_recording`
   (``aclm-airspace fetch-adsb``): ``pip download traffic==2.13 --no-deps`` through the
   package registry pip is configured for, then the one file is taken out of the wheel (a zip)
   and its SHA-1 checked.
"""
from __future__ import annotations

import hashlib
import os
import subprocess
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path

from aclm_airspace.compiled import PACKAGE_DIR, ScenarioError, cache_dir

__all__ = ["Recording", "RECORDINGS", "adsb_dir", "adsb_cache_dir", "find_recording", "recording_or_reason",
           "fetch_recording", "extract_from_wheel"]

PREFIX = "adsb:"


@dataclass(frozen=True)
class Recording:
    """A file inside a PyPI distribution: ``package==version``, path inside the wheel, SHA-1."""

    package: str
    version: str
    member: str
    sha1: str
    what: str


RECORDINGS = {
    "quickstart.json.gz": Recording(
        "traffic", "2.13", "traffic/data/samples/collections/quickstart.json.gz",
        "4c95906f13db01a57093588d3b63c44bf22b32f5",
        "OpenSky state vectors, Paris area, 2021-10-07 12:00-15:00 UTC (traffic sample data, MIT)"),
}


def adsb_dir() -> Path:
    """$ACLM_ADSB_DIR, default <repo>/../shared/adsb."""
    env = os.environ.get("ACLM_ADSB_DIR")
    return Path(env) if env else PACKAGE_DIR.parents[1].parent / "shared" / "adsb"


def adsb_cache_dir() -> Path:
    """$ACLM_ADSB_CACHE, default <airspace cache>/adsb."""
    env = os.environ.get("ACLM_ADSB_CACHE")
    return Path(env) if env else cache_dir() / "adsb"


def find_recording(name: str) -> Path:
    """Absolute path of recording ``name``; raises saying where it looked and how to fetch it."""
    places = [adsb_dir() / name, adsb_cache_dir() / name]
    for p in places:
        if p.is_file():
            return p.resolve()
    how = (f"run `aclm-airspace fetch-adsb {name}` to download it from PyPI "
           f"({RECORDINGS[name].package}=={RECORDINGS[name].version})" if name in RECORDINGS else
           "put it in one of those folders")
    raise ScenarioError(f"ADS-B recording {name!r} not found in {places[0].parent} ($ACLM_ADSB_DIR) nor "
                        f"{places[1].parent} ($ACLM_ADSB_CACHE); {how}")


def recording_or_reason(name: str) -> tuple[Path | None, str]:
    """(path, "") when :func:`find_recording` finds ``name``, else (None, why not): for skips."""
    try:
        return find_recording(name), ""
    except ScenarioError as exc:
        return None, str(exc)


def _sha1(data: bytes) -> str:
    return hashlib.sha1(data).hexdigest()  # noqa: S324 - a content check against a published sum


def extract_from_wheel(wheel: str | Path, rec: Recording, dest: str | Path) -> Path:
    """Take ``rec.member`` out of ``wheel``, check its SHA-1, write it to ``dest`` (atomically)."""
    wheel, dest = Path(wheel), Path(dest)
    try:
        with zipfile.ZipFile(wheel) as zf:
            data = zf.read(rec.member)
    except KeyError:
        raise ScenarioError(f"{wheel}: has no {rec.member}") from None
    except (OSError, zipfile.BadZipFile) as exc:
        raise ScenarioError(f"{wheel}: not a readable wheel ({exc})") from None
    got = _sha1(data)
    if got != rec.sha1:
        raise ScenarioError(f"{wheel}: {rec.member} has SHA-1 {got}, expected {rec.sha1}")
    dest.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=dest.parent, suffix=".part")
    with os.fdopen(fd, "wb") as fh:
        fh.write(data)
    os.chmod(tmp, 0o644)
    os.replace(tmp, dest)
    return dest


def fetch_recording(name: str = "quickstart.json.gz", dest_dir: str | Path | None = None,
                    pip_args: tuple[str, ...] = ()) -> Path:
    """Download the wheel holding recording ``name`` with pip and extract the file into ``dest_dir``
    (default :func:`adsb_cache_dir`). pip's own progress bar shows on the terminal."""
    if name not in RECORDINGS:
        raise ScenarioError(f"unknown recording {name!r} (known: {sorted(RECORDINGS)})")
    rec = RECORDINGS[name]
    dest = Path(dest_dir or adsb_cache_dir()) / name
    if dest.is_file() and _sha1(dest.read_bytes()) == rec.sha1:
        return dest
    with tempfile.TemporaryDirectory(prefix="aclm-fetch-") as tmp:
        cmd = [sys.executable, "-m", "pip", "download", f"{rec.package}=={rec.version}", "--no-deps",
               "--only-binary=:all:", "--disable-pip-version-check", "-d", tmp, *pip_args]
        print(f"fetching {name}: {' '.join(cmd[2:])}", file=sys.stderr, flush=True)
        proc = subprocess.run(cmd, stdout=sys.stderr, stderr=sys.stderr, check=False)
        wheels = sorted(Path(tmp).glob(f"{rec.package}-{rec.version}-*.whl"))
        if proc.returncode != 0 or not wheels:
            raise ScenarioError(f"pip download {rec.package}=={rec.version} failed (exit {proc.returncode}); "
                                "check the network or pip's index configuration")
        return extract_from_wheel(wheels[0], rec, dest)
