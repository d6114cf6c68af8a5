"""Records of runs, in one place: the checked output folder, atomic files, package versions, and what a stored
result was computed from (a fingerprint of the code and tables, a hash of a whole case).

A cache or a resumed run may reuse a stored result only when the hash of its full case matches: decision
vector, scenario, perturbation and level, settings, package version and the fingerprint of the package's
source and of the vehicle tables (never a silent reuse).
"""

from __future__ import annotations

import functools
import hashlib
import json
import math
import os
import platform
from pathlib import Path

#: the packages a result depends on, recorded in every run.json
RECORDED_PACKAGES = ("nasp_drake", "drake", "pygmo", "numba", "numpy", "scipy", "pandas")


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


def atomic_write_bytes(path: Path, data: bytes):
    """Write ``data`` to ``path`` through a synced temporary file beside it, so that a reader (or a run killed
    mid-write) never sees half a file."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    with open(tmp, "wb") as fh:
        fh.write(data)
        fh.flush()
        os.fsync(fh.fileno())
    os.replace(tmp, path)


def atomic_write(path: Path, text: str):
    """:func:`atomic_write_bytes` of ``text`` (UTF-8)."""
    atomic_write_bytes(path, text.encode())


def versions() -> dict:
    """Versions of Python and of the packages a result depends on (None where one is not installed)."""
    from importlib.metadata import PackageNotFoundError, version

    out = {"python": platform.python_version()}
    for name in RECORDED_PACKAGES:
        try:
            out[name] = version(name)
        except PackageNotFoundError:
            out[name] = None
    return out


def fingerprints(table_dir) -> dict:
    """The code and table fingerprints a run.json records."""
    return {"code": code_fingerprint(), "tables": tables_fingerprint(table_dir)}




_PACKAGE = Path(__file__).resolve().parents[1]


@functools.lru_cache(maxsize=None)
def _files_digest(root: str, patterns: tuple) -> str:
    h = hashlib.sha256()
    base = Path(root)
    for pattern in patterns:
        for path in sorted(base.rglob(pattern)):
            if "__pycache__" in path.parts:
                continue
            h.update(str(path.relative_to(base)).encode())
            h.update(path.read_bytes())
    return h.hexdigest()[:16]


def code_fingerprint() -> str:
    """Hash of the package's Python sources and the sensitivity package (16 hex digits)."""
    parts = [_files_digest(str(_PACKAGE), ("*.py",))]
    sens = _PACKAGE.parent / "sensitivity"
    if sens.is_dir():
        parts.append(_files_digest(str(sens), ("*.py",)))
    return hashlib.sha256("".join(parts).encode()).hexdigest()[:16]


def tables_fingerprint(table_dir) -> str:
    """Hash of the vehicle tables a run reads (16 hex digits)."""
    return _files_digest(str(Path(table_dir).resolve()), ("*.csv", "*.json", "*.npz"))


def _plain(value):
    """JSON-able form of a case (dataclasses, named tuples, numpy values), floats exact (repr)."""
    import dataclasses

    import numpy as np
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value)}
    if hasattr(value, "_asdict"):
        return _plain(value._asdict())
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in sorted(value.items())}
    if isinstance(value, (list, tuple, np.ndarray)):
        return [_plain(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return repr(float(value)) if not math.isfinite(value) else float(value).hex()
    return value


def case_hash(*parts) -> str:
    """Hash (16 hex digits) of everything a result depends on; floats enter exactly."""
    text = json.dumps([_plain(p) for p in parts], sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def derived_seed(*parts) -> int:
    """A seed in [0, 2^32) derived from ``parts`` (e.g. a command's seed, the run's optimiser seed and its launch
    time): runs of different seeds or launch times draw independent samples; the same parts, the same seed."""
    text = json.dumps([_plain(p) for p in parts], separators=(",", ":"))
    return int.from_bytes(hashlib.sha256(text.encode()).digest()[:4], "little")
