"""Results streamed to Parquet as chunks complete, resumed after a kill, merged in sample order.

Layout of a run's table ``<name>.parquet``: while the run goes, every finished chunk is one
file ``<name>.parquet.parts/chunk-<id>.parquet`` (a Parquet dataset, written to a temporary
name and renamed, so a killed run leaves only whole chunks), beside ``job.json`` holding the
inputs' fingerprint (:func:`aclm_planner.coverage.job.fingerprint`). ``--resume`` keeps the
chunks already there when the fingerprint matches and plans only the others; a different
fingerprint is refused (RESUME_MISMATCH) rather than mixing two runs. When every chunk is
in, :meth:`ChunkStore.finish` writes ``<name>.parquet`` sorted by ``sample`` and removes the
parts: the same inputs give the same file whatever the number of workers or the order in
which chunks finished.
"""
from __future__ import annotations

import json
import os
import shutil
from pathlib import Path

import numpy as np
import pyarrow as pa
import pyarrow.parquet as pq

from aclm_planner.coverage.routes import CoverageError, CoverageErrorCode

__all__ = ["ChunkStore", "read_table"]


class ChunkStore:
    """The parts folder of one table (module docstring)."""

    def __init__(self, table_path: str | Path, fingerprint: str, resume: bool) -> None:
        self.table_path = Path(table_path)
        self.parts = self.table_path.with_name(self.table_path.name + ".parts")
        meta = self.parts / "job.json"
        if self.parts.exists() and resume:
            try:
                old = json.loads(meta.read_text(encoding="utf-8")).get("fingerprint")
            except (OSError, ValueError):
                old = None
            if old != fingerprint:
                raise CoverageError(CoverageErrorCode.RESUME_MISMATCH,
                                    f"--resume: {self.parts} holds results of other inputs (or no job.json); "
                                    "remove it or run without --resume")
        elif self.parts.exists():
            shutil.rmtree(self.parts)
        self.parts.mkdir(parents=True, exist_ok=True)
        meta.write_text(json.dumps({"fingerprint": fingerprint}) + "\n", encoding="utf-8")

    def done_chunks(self) -> set[int]:
        """Ids of the chunks already written (whole files only)."""
        return {int(p.stem.split("-")[1]) for p in self.parts.glob("chunk-*.parquet")}

    def write_chunk(self, chunk_id: int, columns: dict[str, list | np.ndarray]) -> None:
        """Write one finished chunk atomically."""
        tmp = self.parts / f".chunk-{chunk_id:07d}.tmp"
        pq.write_table(pa.table(columns), tmp)
        os.replace(tmp, self.parts / f"chunk-{chunk_id:07d}.parquet")

    def finish(self) -> pa.Table:
        """Merge the parts into the table file, sorted by ``sample``; remove the parts; the table."""
        files = sorted(self.parts.glob("chunk-*.parquet"))
        table = pa.concat_tables([pq.read_table(f) for f in files]).sort_by("sample")
        tmp = self.table_path.with_name(self.table_path.name + ".tmp")
        pq.write_table(table, tmp)
        os.replace(tmp, self.table_path)
        shutil.rmtree(self.parts)
        return table


def read_table(path: str | Path) -> pa.Table:
    """A coverage table written by :meth:`ChunkStore.finish`."""
    return pq.read_table(path)
