"""numba's on-disk cache of the compiled kernels, keyed to the kernels' source (command line: nasp_drake.cache).

numba (``cache=True``) invalidates a cached function when *its own* source file changes, not when
a kernel it calls changes in another file. Importing :mod:`nasp_drake` therefore sets
``NUMBA_CACHE_DIR`` (when the user has not set it) to a folder named after a hash of every
kernel source of the package (each ``.py`` file that uses numba) and the numba version: any edit
of a kernel gives a fresh folder and a full recompilation; nothing stale can be loaded. The
folders live under ``$NASP_DRAKE_CACHE`` or ``$XDG_CACHE_HOME/nasp_drake`` (``~/.cache/nasp_drake``);
folders of older sources are pruned, the newest few kept.
"""

from __future__ import annotations

import hashlib
import os
import re
import shutil
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1]
#: folders that hold kernels (nasp_drake and the sensitivity package beside it, if present)
KERNEL_ROOTS = (PACKAGE, PACKAGE.parent / "sensitivity")
CACHE_ENV = "NASP_DRAKE_CACHE"
#: how many per-source folders to keep (other worktrees / branches share the root)
KEEP = 8
#: a module-level numba import (kernels are module-level @njit functions); a function that imports numba
#: only to read its thread settings (the optimiser, the scale-out) holds no kernel; the hot kernels use
#: nasp_drake.runtime.jit's decorator
_USES_NUMBA = re.compile(r"^(from numba|import numba|from (\.+|nasp_drake\.)(runtime\.)?jit import)\b", re.MULTILINE)


def kernel_sources(roots=KERNEL_ROOTS) -> list[Path]:
    """The inputs of the cache key, sorted: every .py file under ``roots`` that uses numba, and every module
    of the package those import, transitively (kernels read the constants of e.g. gnc/layout.py as globals)."""
    pending = []
    for root in roots:
        if root.is_dir():
            pending += [p for p in root.rglob("*.py")
                        if p != Path(__file__).resolve() and _USES_NUMBA.search(p.read_text(encoding="utf-8", errors="replace"))]
    found = set()
    while pending:
        path = pending.pop()
        if path in found:
            continue
        found.add(path)
        pending += _package_imports(path)
    return sorted(found)


_FROM_IMPORT = re.compile(r"^[ \t]*from[ \t]+(\.+[\w.]*|nasp_drake(?:\.[\w.]*)?)[ \t]+import[ \t]+(\([^)]*\)|[^\n]+)",
                          re.MULTILINE)


def _package_imports(path: Path) -> list[Path]:
    """Files of this package that ``path`` imports with relative or ``nasp_drake.`` imports (module level or not)."""
    out = []
    for module, names in _FROM_IMPORT.findall(path.read_text(encoding="utf-8", errors="replace")):
        level = len(module) - len(module.lstrip("."))
        if level:
            base = path.parent
            for _ in range(level - 1):
                base = base.parent
        else:
            base = PACKAGE.parent
        parts = [part for part in module.lstrip(".").split(".") if part]
        target = base.joinpath(*parts)
        candidates = [target.with_suffix(".py") if parts else None, target / "__init__.py"]
        for name in re.sub(r"#[^\n]*", "", names).strip("()").split(","):
            name = name.split(" as ")[0].strip()
            if name.isidentifier():
                candidates.append(target / f"{name}.py")
        out += [c.resolve() for c in candidates if c is not None and c.is_file()]
    return out


def source_hash(roots=KERNEL_ROOTS) -> str:
    """SHA-256 (first 16 hex digits) of the kernel sources' relative paths and contents and numba's version."""
    digest = hashlib.sha256()
    try:
        from importlib.metadata import version
        digest.update(version("numba").encode())
    except Exception:  # noqa: BLE001 - numba's version only sharpens the key
        pass
    base = PACKAGE.parent
    for path in kernel_sources(roots):
        digest.update(str(path.relative_to(base) if path.is_relative_to(base) else path).encode())
        digest.update(b"\0")
        digest.update(path.read_bytes())
        digest.update(b"\0")
    return digest.hexdigest()[:16]


def cache_root() -> Path:
    """Parent of the per-source cache folders."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    xdg = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(xdg) / "nasp_drake"


def source_keyed_cache_dir(roots=KERNEL_ROOTS) -> Path:
    """The cache folder for the kernel sources as they are now."""
    return cache_root() / f"numba-{source_hash(roots)}"


def use_source_keyed_cache() -> Path | None:
    """Point numba at :func:`source_keyed_cache_dir` unless ``NUMBA_CACHE_DIR`` is set; returns the folder used.

    Works also when numba is already imported (its config is updated, before any nasp_drake kernel is
    decorated).
    """
    if os.environ.get("NUMBA_CACHE_DIR"):
        return Path(os.environ["NUMBA_CACHE_DIR"])
    folder = source_keyed_cache_dir()
    try:
        folder.mkdir(parents=True, exist_ok=True)
    except OSError:
        return None  # unwritable home: numba falls back to its own locations (__pycache__)
    os.environ["NUMBA_CACHE_DIR"] = str(folder)
    if "numba" in sys.modules:
        from numba.core import config
        config.CACHE_DIR = str(folder)
    _prune(folder)
    return folder


def _prune(current: Path, keep=KEEP):
    others = sorted((p for p in current.parent.glob("numba-*") if p.is_dir() and p != current),
                    key=lambda p: p.stat().st_mtime, reverse=True)
    for stale in others[keep - 1:]:
        shutil.rmtree(stale, ignore_errors=True)
