"""nasp_drake: 6-DoF ascent of the NASA winged-cone space plane (TM-102610) as a Drake Diagram.

Reproduces de Vries (TU Delft, 2022): US76 atmosphere and J2 gravity over a rotating
spherical Earth, NDI/INDI guidance and control, MOEA/D ascent optimisation, launch-window
extension by banking, and sensitivity studies.

Importing the package points numba's on-disk cache at a folder named after a hash of the
package's kernel sources (:mod:`nasp_drake.runtime.kernel_cache`), unless ``NUMBA_CACHE_DIR`` is already set:
numba checks only the source file of the function it loads, so a kernel edited in another file
would otherwise be run stale by its cached callers.
"""

__version__ = "0.1.0"

from .runtime.kernel_cache import use_source_keyed_cache as _use_source_keyed_cache  # noqa: E402

_use_source_keyed_cache()
