"""Atomic file output, and the folder where cdi keeps what it can rebuild.

A reader never sees a half-written file, and errors leave none. The cache folder holds analysed
grammars and the JVM's class archive of ENHSP.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

__all__ = ["cache_dir", "write_text_atomic"]


def write_text_atomic(path: str | os.PathLike[str], text: str) -> None:
    """Write ``text`` to ``path`` through a temporary file in the same folder and a rename."""
    target = Path(path)
    fd, tmp = tempfile.mkstemp(dir=target.parent or ".", prefix=f".{target.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, target)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def cache_dir() -> str | None:
    """Return cdi's cache folder, created if needed; ``None``: no cache.

    The folder is ``$CDI_CACHE_DIR``, else ``$XDG_CACHE_HOME/cdi`` or ``~/.cache/cdi``;
    ``CDI_CACHE_DIR=''`` disables the cache, as does a folder that cannot be created.
    """
    root = os.environ.get("CDI_CACHE_DIR")
    if root is None:
        base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
        root = os.path.join(base, "cdi")
    if not root:
        return None
    try:
        os.makedirs(root, exist_ok=True)
    except OSError:
        return None
    return root
