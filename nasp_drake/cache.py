"""Clear or locate numba's on-disk cache of nasp_drake's compiled kernels.

    python -m nasp_drake.cache            # remove every cached kernel of nasp_drake
    python -m nasp_drake.cache --where    # print the cache folder in use

The cache folder is keyed to a hash of the kernel sources (:mod:`nasp_drake.runtime.kernel_cache`), set on
import of nasp_drake: editing a kernel needs no clearing. Clearing frees the disk space.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from .runtime.kernel_cache import PACKAGE, cache_root


def clear_cache(root: Path = PACKAGE) -> int:
    """Remove the cached kernels: the source-keyed folders and any left in the package's __pycache__."""
    removed = 0
    for pattern in ("*.nbi", "*.nbc"):
        for base in (root, cache_root()):
            if base.is_dir():
                for path in base.rglob(pattern):
                    path.unlink(missing_ok=True)
                    removed += 1
    return removed


def main(argv=None):
    parser = argparse.ArgumentParser(prog="python -m nasp_drake.cache", description=__doc__.split("\n\n")[0])
    parser.add_argument("--where", action="store_true", help="print the cache folder in use and exit")
    args = parser.parse_args(argv)
    if args.where:
        print(os.environ.get("NUMBA_CACHE_DIR", "(numba default: __pycache__ beside each module)"))
        return 0
    print(f"removed {clear_cache()} cached kernel files (under {cache_root()} and {PACKAGE})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
