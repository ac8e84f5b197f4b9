"""Job directories keyed by content (pyiron / signac style).

A job directory holds the scene (``scene.json``), the rendered inputs, ``plan.json``, the
LIGGGHTS log and screen output, ``status.json`` and the outputs (``summary.json`` last).
The hash covers the canonical scene, the template version, the LIGGGHTS version and the
rendered input files, so an identical request finds its finished job and a changed template or
binary does not.
Every file the workbench writes is written atomically (temporary file + rename): a killed
run never leaves a half-written file that looks complete.
"""

from __future__ import annotations

import hashlib
import json
import os
import socket
import tempfile
import time
from pathlib import Path
from typing import Any

STATES = ("created", "running", "finished", "failed")


def job_hash(canonical_scene: str, template_version: str, liggghts_version: str,
             rendered: dict[str, str] | None = None) -> str:
    """SHA-256 over the scene, the template and LIGGGHTS versions and the rendered files.

    Including the rendered files means that even an unversioned change of a template gives a
    new job instead of silently reusing an old one.
    """
    h = hashlib.sha256()
    files = "".join(f"{k}\0{v}\0" for k, v in sorted((rendered or {}).items()))
    for part in (canonical_scene, template_version, liggghts_version, files):
        h.update(part.encode())
        h.update(b"\0")
    return h.hexdigest()


def atomic_write(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` via a temporary file in the same folder and a rename."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w") as fh:
            fh.write(text)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise


def atomic_write_json(path: Path, data: Any) -> None:
    atomic_write(path, json.dumps(data, indent=2, sort_keys=False, default=_json_default) + "\n")


def _json_default(obj: Any) -> Any:
    if hasattr(obj, "tolist"):
        return obj.tolist()
    if hasattr(obj, "item"):
        return obj.item()
    raise TypeError(f"not JSON serialisable: {type(obj).__name__}")


class JobDir:
    """One run's directory."""

    def __init__(self, path: Path | str, digest: str):
        self.path = Path(path)
        self.digest = digest

    @property
    def status_file(self) -> Path:
        return self.path / "status.json"

    def status(self) -> dict[str, Any] | None:
        try:
            return json.loads(self.status_file.read_text())
        except (FileNotFoundError, json.JSONDecodeError):
            return None

    def foreign(self) -> bool:
        """True when the directory holds a different job."""
        st = self.status()
        return st is not None and st.get("hash") != self.digest

    def is_finished(self) -> bool:
        st = self.status()
        return (st is not None and st.get("hash") == self.digest
                and st.get("state") == "finished" and (self.path / "summary.json").exists())

    def set_state(self, state: str, **info: Any) -> None:
        if state not in STATES:
            raise ValueError(state)
        st = self.status() or {}
        if st.get("hash") != self.digest:
            st = {}
        now = time.strftime("%Y-%m-%dT%H:%M:%S%z")
        st.update(hash=self.digest, state=state, host=socket.gethostname(), updated=now)
        st.setdefault("created", now)
        if state == "running":
            st["started"] = now
            st.pop("error", None)
        if state in ("finished", "failed"):
            st["ended"] = now
        st.update(info)
        atomic_write_json(self.status_file, st)

    def summary(self) -> dict[str, Any]:
        return json.loads((self.path / "summary.json").read_text())
