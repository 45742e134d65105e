"""Where the package finds its generated artefacts and templates.

In a source checkout (editable install) they are the repository's ``generated/`` and ``templates/``;
in a wheel they travel inside the package as ``vangogh_codegen/_generated`` and
``vangogh_codegen/_templates``.
"""

from __future__ import annotations

import os
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent
REPO_DIR = PACKAGE_DIR.parent


def _pick(inside: str, repo: str) -> Path:
    packaged = PACKAGE_DIR / inside
    if packaged.is_dir():
        return packaged
    return REPO_DIR / repo


def generated_dir() -> Path:
    """The generated artefacts the runtime loads (override with VANGOGH_GENERATED_DIR)."""
    env = os.environ.get("VANGOGH_GENERATED_DIR")
    return Path(env) if env else _pick("_generated", "generated")


def templates_dir() -> Path:
    return _pick("_templates", "templates")


def cache_dir() -> Path:
    """Compiled kernels, cached by content hash (override with VANGOGH_CACHE_DIR)."""
    env = os.environ.get("VANGOGH_CACHE_DIR")
    if env:
        return Path(env)
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "vangogh-codegen"


def prebuilt_dir() -> Path:
    """Libraries a platform wheel carries, compiled when the wheel was built (``setup.py``), named by the
    content hash of their sources and flags: a source tree has none, an edited model misses them."""
    return PACKAGE_DIR / "_lib"
