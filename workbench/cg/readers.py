"""Streaming readers for the coarse-graining: particle dumps through MDAnalysis, contact
dumps through pandas' C parser. Both read one frame at a time (memory bounded by a frame).

MDAnalysis (``format="LAMMPSDUMP"``) does no unit conversion for dumps and needs ``dt``
(s per step) for times; it stores positions as float32, so the contact reader, which feeds
sums over branch vectors, is our own and keeps float64. ``ParticleFrames(...,
reader="numpy")`` reads the particle dump with the workbench's own numpy reader instead
(float64, and it reads the ci-shear dump 1.4x faster than MDAnalysis; the same frames,
checked in the tests).
"""

from __future__ import annotations

import io
import warnings
from collections.abc import Iterator
from dataclasses import dataclass
from itertools import islice
from pathlib import Path

import numpy as np
import pandas as pd

from workbench.measure.dumps import DumpFormatError, read_header


def _count_frames(path: Path, mark: bytes = b"ITEM: TIMESTEP", chunk: int = 1 << 24) -> int:
    """Frames in a dump, counted in 16 MiB chunks (a marker split across two chunks is found
    through the carried-over tail)."""
    count, tail = 0, b""
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(chunk), b""):
            buf = tail + block
            count += buf.count(mark)
            tail = buf[-(len(mark) - 1):]
    return count


@dataclass
class ParticleFrame:
    step: int
    time: float
    ids: np.ndarray
    pos: np.ndarray
    vel: np.ndarray
    extra: dict[str, np.ndarray]


class ParticleFrames:
    """Frames of a ``dump custom`` file via MDAnalysis; ``extra`` columns (e.g. radius,
    mass) land in ``frame.extra``. A missing column is an error naming the file."""

    def __init__(self, path: str | Path, dt: float, extra=("radius", "mass"),
                 reader: str = "mdanalysis"):
        import MDAnalysis as mda

        if reader not in ("mdanalysis", "numpy"):
            raise ValueError(f"reader {reader!r}; allowed 'mdanalysis', 'numpy'")
        self.reader = reader
        self.path = Path(path)
        with open(self.path) as fh:
            head = [next(fh) for _ in range(9)]
        columns = head[8].split()[2:]
        if all(c in columns for c in ("omegax", "omegay", "omegaz")):
            extra = (*extra, "omegax", "omegay", "omegaz")  # rotational fields when present
        missing = [c for c in ("id", "vx", "vy", "vz", *extra) if c not in columns]
        if missing:
            raise DumpFormatError(f"{self.path}: frame 0: missing column(s) {missing} "
                                  f"(has {', '.join(columns)})")
        self.extra = tuple(extra)
        self.dt = dt
        if reader == "numpy":
            self._n = _count_frames(self.path)
            return
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            try:
                self.universe = mda.Universe(str(self.path), format="LAMMPSDUMP",
                                             topology_format="LAMMPSDUMP",
                                             additional_columns=list(extra), dt=dt)
            except (ValueError, IndexError, EOFError) as exc:
                raise DumpFormatError(f"{self.path}: {exc}") from exc

    def __len__(self) -> int:
        return self._n if self.reader == "numpy" else len(self.universe.trajectory)

    def frames(self, start=None, stop=None, step=None) -> Iterator[ParticleFrame]:
        if self.reader == "numpy":
            from workbench.measure.dumps import iter_frames

            cols = ["id", "x", "y", "z", "vx", "vy", "vz", *self.extra]
            frames = iter_frames(self.path, required=cols)
            for f in islice(frames, *slice(start, stop, step).indices(len(self))):
                yield ParticleFrame(f.step, f.step * self.dt, f["id"].astype(int),
                                    np.stack([f["x"], f["y"], f["z"]], axis=1),
                                    np.stack([f["vx"], f["vy"], f["vz"]], axis=1),
                                    {k: f[k] for k in self.extra})
            return
        ids = self.universe.atoms.ids
        for ts in self.universe.trajectory[start:stop:step]:
            yield ParticleFrame(int(ts.data["step"]), float(ts.time), ids,
                                ts.positions.astype(float), ts.velocities.astype(float),
                                {k: np.asarray(ts.data[k], dtype=float) for k in self.extra})


@dataclass
class ContactFrame:
    step: int
    data: pd.DataFrame


def contact_frames(path: str | Path, columns: list[str]) -> Iterator[ContactFrame]:
    """Frames of a ``dump local`` file of ``compute pair/gran/local``; ``columns`` names the
    values after the index column. The numeric block of each frame goes through pandas' C
    parser (no per-line Python)."""
    path = Path(path)
    with path.open() as fh:
        index = 0
        while True:
            header = read_header(fh, path, index)
            if header is None:
                return
            step, n, _, cols = header
            if len(cols) != len(columns) + 1:
                raise DumpFormatError(f"{path}: frame {index} (step {step}): {len(cols)} "
                                      f"columns, expected {len(columns) + 1}")
            block = "".join(islice(fh, n))
            if block.count("\n") < n:
                raise DumpFormatError(f"{path}: frame {index} (step {step}): truncated")
            df = pd.read_csv(io.StringIO(block), sep=" ", header=None, engine="c",
                             names=["index", *columns], usecols=range(len(columns) + 1),
                             dtype=np.float64) if n else pd.DataFrame(columns=["index",
                                                                             *columns])
            yield ContactFrame(step, df)
            index += 1
