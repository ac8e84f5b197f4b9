"""Names that become file names: a scene's or a sweep's name must be a short, safe file-name
component, and every path built from one stays under its root.

>>> name_problem("ci-shear") is None, name_problem("../escaped").startswith("may hold only")
(True, True)
>>> safe_child("/runs", "ci-shear-0123abcd4567").as_posix()
'/runs/ci-shear-0123abcd4567'
"""

from __future__ import annotations

import re
from pathlib import Path

from .fields import Refusal

NAME_RULE = ("1 to 64 characters: letters, digits and '.', '_', '-', starting with a letter or "
             "a digit")
NAME_PATTERN = r"[A-Za-z0-9][A-Za-z0-9._-]{0,63}"  # and no '..' (checked apart)
_NAME = re.compile(NAME_PATTERN)


def name_problem(name: object) -> str | None:
    """Why ``name`` is not a safe name (None when it is)."""
    if not isinstance(name, str) or not name:
        return f"must be a non-empty string; allowed {NAME_RULE}"
    if len(name) > 64:
        return f"is {len(name)} characters long; allowed {NAME_RULE}"
    if not _NAME.fullmatch(name) or ".." in name:
        return ("may hold only letters, digits and '.', '_', '-' (no path separators, '..', "
                f"spaces or control characters); allowed {NAME_RULE}")
    return None


def safe_child(root: str | Path, name: str) -> Path:
    """``root / name``, refused unless ``name`` is a safe name and the result lies under
    ``root`` (resolved, symbolic links included)."""
    problem = name_problem(name)
    if problem:
        raise Refusal(f"name {name!r} {problem}")
    root = Path(root)
    child = root / name
    if not child.resolve().is_relative_to(root.resolve()):
        raise Refusal(f"{child} leaves {root}")
    return child
