"""Streaming readers for the coarse-graining: particle dumps (text through MDAnalysis or the
workbench's numpy reader; binary ``.bin`` dumps through :mod:`workbench.measure.binary_dump`)
and contact dumps (``dump local`` of ``compute pair/gran/local``) through pandas' C parser.
Memory is bounded by one frame (particles) or one read block of ``chunk_bytes`` (contacts).

MDAnalysis (``format="LAMMPSDUMP"``) does no unit conversion for dumps and needs ``dt``
(s per step) for times; it stores positions as float32 and cannot read binary dumps, so the
other readers are our own and keep float64 (the same frames, checked in the tests).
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

from dem_inputs.contacts import SETS, contact_columns
from workbench.measure.binary_dump import count_binary_frames, is_binary
from workbench.measure.dumps import DumpFormatError, iter_frames

READERS = ("auto", "mdanalysis", "numpy", "binary")
#: LIGGGHTS's per-atom virial (``compute sp all stress/atom pair``) as the templates dump it
VIRIAL = tuple(f"c_sp[{k}]" for k in range(1, 7))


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
    """Frames of a ``dump custom`` file; ``extra`` columns (e.g. radius, mass) land in
    ``frame.extra``. A missing column is an error naming the file.

    ``reader``: ``"auto"`` (binary for a ``.bin`` file, else MDAnalysis), ``"mdanalysis"``,
    ``"numpy"`` (text, float64) or ``"binary"``. A binary dump stores no column names: pass
    ``columns`` (the ``dump custom`` arguments, kept in a workbench job's ``plan.json``).
    """

    def __init__(self, path: str | Path, dt: float, extra=("radius", "mass"),
                 reader: str = "auto", columns: list[str] | None = None):
        if reader not in READERS:
            raise ValueError(f"reader {reader!r}; allowed {', '.join(map(repr, READERS))}")
        self.path = Path(path)
        if reader == "auto":
            reader = "binary" if is_binary(self.path) else "mdanalysis"
        self.reader = reader
        if reader == "binary":
            if columns is None:
                raise DumpFormatError(f"{self.path}: a binary dump stores no column names; "
                                      "pass columns= (the dump custom arguments)")
        else:
            with open(self.path) as fh:
                head = [next(fh, "") for _ in range(9)]
            if not head[8].startswith("ITEM: ATOMS"):
                raise DumpFormatError(f"{self.path}: frame 0: not a text dump custom file")
            columns = head[8].split()[2:]
        self.columns = list(columns)
        if all(c in self.columns for c in ("omegax", "omegay", "omegaz")):
            extra = (*extra, "omegax", "omegay", "omegaz")  # rotational fields when present
        if reader != "mdanalysis" and all(c in self.columns for c in VIRIAL):
            extra = (*extra, *VIRIAL)  # the per-atom virial, for contact stresses
        missing = [c for c in ("id", "x", "y", "z", "vx", "vy", "vz", *extra)
                   if c not in self.columns]
        if missing:
            raise DumpFormatError(f"{self.path}: frame 0: missing column(s) {missing} "
                                  f"(has {', '.join(self.columns)})")
        self.extra = tuple(extra)
        self.dt = dt
        if reader == "binary":
            self._n = count_binary_frames(self.path)
        elif reader == "numpy":
            self._n = _count_frames(self.path)
        else:
            import MDAnalysis as mda

            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                try:
                    self.universe = mda.Universe(str(self.path), format="LAMMPSDUMP",
                                                 topology_format="LAMMPSDUMP",
                                                 additional_columns=list(extra), dt=dt)
                except (ValueError, IndexError, EOFError) as exc:
                    raise DumpFormatError(f"{self.path}: {exc}") from exc
            self._n = len(self.universe.trajectory)

    def __len__(self) -> int:
        return self._n

    def frames(self, start=None, stop=None, step=None) -> Iterator[ParticleFrame]:
        if self.reader in ("numpy", "binary"):
            cols = ["id", "x", "y", "z", "vx", "vy", "vz", *self.extra]
            index = [self.columns.index(c) for c in cols]
            frames = iter_frames(self.path, required=cols, columns=self.columns)
            for f in islice(frames, *slice(start, stop, step).indices(len(self))):
                data = f.data[:, index]
                yield ParticleFrame(f.step, f.step * self.dt, data[:, 0].astype(int),
                                    data[:, 1:4], data[:, 4:7],
                                    {k: data[:, 7 + i] for i, k in enumerate(self.extra)})
            return
        ids = self.universe.atoms.ids
        for ts in self.universe.trajectory[start:stop:step]:
            yield ParticleFrame(int(ts.data["step"]), float(ts.time), ids,
                                ts.positions.astype(float), ts.velocities.astype(float),
                                {k: np.asarray(ts.data[k], dtype=float) for k in self.extra})


@dataclass
class ContactFrame:
    """One contact frame: ``array`` (contacts x values, float64) named by ``columns``;
    ``frame["fx"]`` is a column, ``frame[["fx", "fy", "fz"]]`` an (n, 3) array and ``.data``
    a pandas DataFrame view."""

    step: int
    columns: list[str]
    array: np.ndarray

    def __len__(self) -> int:
        return len(self.array)

    def __getitem__(self, names: str | list[str]) -> np.ndarray:
        try:
            if isinstance(names, str):
                return self.array[:, self.columns.index(names)]
            return self.array[:, [self.columns.index(c) for c in names]]
        except ValueError:
            raise KeyError(f"column(s) {names!r} not in the contact dump (has "
                           f"{', '.join(self.columns)})") from None

    @property
    def data(self) -> pd.DataFrame:
        return pd.DataFrame(self.array, columns=self.columns, copy=False)


def _contact_header(buf: bytes, a: int, b: int, path: Path, index: int
                    ) -> tuple[int, int, int, int]:
    """``(step, rows, values per row, offset of the first row)`` of the frame ``buf[a:b]``,
    read line by line in place (no copy of the frame)."""
    lines, pos = [], a
    for _ in range(9):
        e = buf.find(b"\n", pos, b)
        if e == -1:
            raise DumpFormatError(f"{path}: frame {index}: truncated header")
        lines.append(buf[pos:e])
        pos = e + 1
    try:
        if not (lines[0].startswith(b"ITEM: TIMESTEP") and lines[2].startswith(b"ITEM: NUMBER")
                and lines[4].startswith(b"ITEM: BOX") and lines[8].startswith(b"ITEM: ")):
            raise ValueError("bad header")
        step, n = int(lines[1]), int(lines[3])
    except ValueError:
        raise DumpFormatError(f"{path}: frame {index}: bad header") from None
    return step, n, len(lines[8].split()) - 2, pos


def _parse_block(data: bytes, ncols: int) -> np.ndarray:
    if not data or data.isspace():
        return np.empty((0, ncols))
    arr = pd.read_csv(io.BytesIO(data), sep=" ", header=None, engine="c",
                      usecols=range(ncols), dtype=np.float64).to_numpy()
    if np.isnan(arr).any():
        raise ValueError("a row with missing values")
    return arr


def contact_frames(path: str | Path, columns: list[str] | None = None,
                   chunk_bytes: int = 1 << 25) -> Iterator[ContactFrame]:
    """Frames of a ``dump local`` file of ``compute pair/gran/local``; ``columns`` names the
    values after the index column (default: the workbench's ``stress`` or ``all`` set, told
    apart by their count). The rows of all frames complete in a read block of ``chunk_bytes``
    go through one call of pandas' C parser (no per-line Python); a truncated frame, a wrong
    column count or a short row is a :class:`DumpFormatError` naming the file and the frame."""
    path = Path(path)
    mark = b"ITEM: TIMESTEP"
    index = 0
    with path.open("rb") as fh:
        buf, eof = b"", False
        while not eof or buf:
            block = fh.read(chunk_bytes) if not eof else b""
            eof = eof or not block
            buf = buf + block if buf else block
            starts = []
            pos = buf.find(mark)
            if pos > 0 and not buf[:pos].isspace():
                raise DumpFormatError(f"{path}: frame {index}: expected 'ITEM: TIMESTEP'")
            while pos != -1:
                starts.append(pos)
                pos = buf.find(mark, pos + len(mark))
            if not starts:
                if buf and not buf.isspace():
                    raise DumpFormatError(f"{path}: frame {index}: expected 'ITEM: TIMESTEP'")
                return
            ends = starts[1:] + [len(buf)]
            if not eof:  # the last frame may continue in the next block
                starts, ends = starts[:-1], ends[:-1]
                if not starts:
                    continue
            heads, datas, view = [], [], memoryview(buf)
            for a, b in zip(starts, ends, strict=True):
                k = index + len(heads)
                step, n, ncols, first = _contact_header(buf, a, b, path, k)
                if columns is None:
                    columns = _columns_for(ncols, path)
                if ncols != len(columns) + 1:
                    raise DumpFormatError(f"{path}: frame {k} (step {step}): {ncols} columns, "
                                          f"expected {len(columns) + 1}")
                rows = buf.count(b"\n", first, b)
                if rows < n:
                    raise DumpFormatError(f"{path}: frame {k} (step {step}): truncated, "
                                          f"{rows} of {n} rows")
                if rows > n:
                    raise DumpFormatError(f"{path}: frame {k} (step {step}): {rows} lines, "
                                          f"the header says {n} rows")
                heads.append((step, n))
                datas.append(view[first:b])  # the rows, not copied
            names = ["index", *columns]
            total = sum(n for _, n in heads)
            try:  # one copy: the rows of all frames joined, then one parse
                arr = _parse_block(b"".join(datas), len(names))
                if len(arr) != total:
                    raise ValueError("row count")
            except (ValueError, pd.errors.ParserError):
                arr = np.concatenate([_checked_frame(bytes(data), len(names), path, index + k,
                                                     *head)
                                      for k, (data, head) in enumerate(zip(datas, heads,
                                                                            strict=True))])
            del datas, view
            buf = buf[ends[-1]:]
            offsets = np.cumsum([0] + [h[1] for h in heads])
            for k, (step, _) in enumerate(heads):
                yield ContactFrame(step, names, arr[offsets[k]:offsets[k + 1]])
            index += len(heads)


def _checked_frame(data: bytes, ncols: int, path: Path, index: int, step: int, n: int
                   ) -> np.ndarray:
    """One frame parsed alone: finds the frame at fault when a block fails to parse."""
    try:
        one = _parse_block(data, ncols)
    except (ValueError, pd.errors.ParserError) as exc:
        raise DumpFormatError(f"{path}: frame {index} (step {step}): {exc}") from None
    if len(one) != n:
        raise DumpFormatError(f"{path}: frame {index} (step {step}): {len(one)} rows, the "
                              f"header says {n}")
    return one


def _columns_for(ncols: int, path: Path) -> list[str]:
    for which in SETS:
        if len(contact_columns(which)) + 1 == ncols:
            return contact_columns(which)
    raise DumpFormatError(f"{path}: {ncols} columns match no known pair/gran/local set "
                          f"({', '.join(f'{w}: {len(contact_columns(w)) + 1}' for w in SETS)}); "
                          "pass columns=")
