"""Streaming reader for LAMMPS/LIGGGHTS ``dump custom`` and ``dump local`` text files.

Frames are read one at a time (memory is bounded by one frame); the numeric block is parsed
in C by numpy, not per line in Python. Errors name the file and the frame: a truncated frame,
a changed particle count (when a fixed count is required) or a missing column.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from itertools import islice
from pathlib import Path

import numpy as np


class DumpFormatError(ValueError):
    """A dump file that does not hold what it should."""


@dataclass
class Frame:
    step: int
    box: np.ndarray  # (3, 2) lo/hi
    columns: list[str]
    data: np.ndarray  # (n, ncol)

    def __len__(self) -> int:
        return len(self.data)

    def __getitem__(self, name: str) -> np.ndarray:
        try:
            return self.data[:, self.columns.index(name)]
        except ValueError:
            raise KeyError(f"column {name!r} not in dump (has {', '.join(self.columns)})") \
                from None

    def take(self, mask: np.ndarray) -> Frame:
        return Frame(self.step, self.box, self.columns, self.data[mask])


def same_count(count0: int | None, n: int, path: Path, index: int, step: int, what: str
               ) -> int:
    """The first frame's row count, checked against frame ``index`` (a dump whose particle
    count changed is refused, naming the file and the frame)."""
    if count0 is not None and n != count0:
        raise DumpFormatError(f"{path}: frame {index} (step {step}): {n} {what}, but the first "
                              f"frame has {count0}")
    return n if count0 is None else count0


def read_header(fh, path: Path, index: int) -> tuple[int, int, np.ndarray, list[str]] | None:
    """The next frame header of a dump (custom or local): ``(step, rows, box, columns)``, or
    None at the end of the file."""
    while True:
        line = fh.readline()
        if not line:
            return None
        if line.startswith("ITEM: TIMESTEP"):
            break
        if line.strip():
            raise DumpFormatError(f"{path}: frame {index}: expected 'ITEM: TIMESTEP', "
                                  f"got {line.strip()[:60]!r}")
    try:
        step = int(fh.readline())
        head = fh.readline()
        if not head.startswith("ITEM: NUMBER OF"):
            raise DumpFormatError(f"{path}: frame {index}: bad header {head!r}")
        n = int(fh.readline())
        if not fh.readline().startswith("ITEM: BOX"):
            raise DumpFormatError(f"{path}: frame {index}: bad box header")
        box = np.array([[float(v) for v in fh.readline().split()[:2]] for _ in range(3)])
        cols_line = fh.readline()
    except ValueError as exc:
        raise DumpFormatError(f"{path}: frame {index}: truncated header ({exc})") from exc
    if not cols_line.startswith("ITEM: "):
        raise DumpFormatError(f"{path}: frame {index} (step {step}): truncated header")
    return step, n, box, cols_line.split()[2:]


def iter_frames(path: str | Path, required: list[str] | None = None,
                fixed_count: bool = True, sort_by: str | None = "id",
                columns: list[str] | None = None) -> Iterator[Frame]:
    """Yield the frames of a dump file in order.

    ``required`` columns must be present; with ``fixed_count`` every frame must hold the same
    number of rows as the first. Rows are sorted by ``sort_by`` when that column exists.
    A binary dump (name ending in ``.bin``, see :mod:`.binary_dump`) stores no column names:
    pass them as ``columns``; a text dump names its own (``columns`` is then ignored).
    """
    path = Path(path)
    if str(path).endswith(".bin"):
        from .binary_dump import iter_binary_frames

        if columns is None:
            raise DumpFormatError(f"{path}: a binary dump stores no column names; pass "
                                  "columns= (the dump custom arguments)")
        yield from iter_binary_frames(path, columns, required, fixed_count, sort_by)
        return
    count0 = None
    with path.open() as fh:
        index = 0
        while True:
            header = read_header(fh, path, index)
            if header is None:
                return
            step, n, box, columns = header
            for col in required or ():
                if col not in columns:
                    raise DumpFormatError(f"{path}: frame {index} (step {step}): missing column "
                                          f"{col!r} (has {', '.join(columns)})")
            if fixed_count:
                count0 = same_count(count0, n, path, index, step, "rows")
            lines = list(islice(fh, n))
            if len(lines) < n:
                raise DumpFormatError(f"{path}: frame {index} (step {step}): truncated, "
                                      f"{len(lines)} of {n} rows")
            if n:
                flat = np.array(" ".join(lines).split(), dtype=float)
                if flat.size != n * len(columns):
                    raise DumpFormatError(f"{path}: frame {index} (step {step}): expected "
                                          f"{len(columns)} values per row")
                data = flat.reshape(n, len(columns))
            else:
                data = np.empty((0, len(columns)))
            if sort_by in columns and n:
                data = data[np.argsort(data[:, columns.index(sort_by)], kind="stable")]
            yield Frame(step, box, columns, data)
            index += 1


def read_ids(path: str | Path) -> np.ndarray:
    """The ``id`` column of a single-frame dump (e.g. ``write_dump group custom F id``)."""
    frames = list(iter_frames(path, required=["id"], fixed_count=False))
    if len(frames) != 1:
        raise DumpFormatError(f"{path}: expected one frame, found {len(frames)}")
    return frames[0]["id"].astype(int)
