"""What every command-line run writes around its results: the checked output folder, atomic files, versions."""

from __future__ import annotations

import os
import platform
from pathlib import Path


def prepare_out_dir(out: Path, flag: str = "--out") -> Path:
    """Create ``out`` (and parents); a ValueError naming the problem if it is a file or not writable."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise ValueError(f"{flag} {out} exists and is not a folder; give a folder path")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"{flag} {out}: cannot create the folder ({exc.strerror})") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise ValueError(f"{flag} {out} is not writable; give a folder you can write to")
    return out


def atomic_write(path: Path, text: str):
    """Write ``text`` to ``path`` through a temporary file, so a reader never sees half a file."""
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(text)
    os.replace(tmp, path)


def versions() -> dict:
    """Versions of Python and of the packages a result depends on (None where one is not installed)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for name in ("nasp_drake", "drake", "numpy", "scipy", "numba", "pandas", "pygmo"):
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out
