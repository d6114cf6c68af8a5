"""Direct calls from the LeafSystems into compiled kernels, without numba's per-call type dispatch.

Calling a numba dispatcher from Python first computes the numba type of every argument and looks
the signature up (for the vehicle bundle, a named tuple of 18 arrays, that alone is about 5 us);
then the compiled wrapper unboxes the arguments. A LeafSystem calls the same kernel with the same
argument types at every evaluation, so it resolves the compiled overload once (:func:`entry_point`)
and calls it directly: the same machine code, about half the call cost (measured: vehicle_loads
14.7 -> 7.0 us per call, its arithmetic 3.3 us).
"""

from __future__ import annotations

#: id of every entry point handed out -> (the entry point, the kernel's name); kept so that a profile can tell
#: a compiled call from the Python around it (nasp_drake.measure.drake_profile's framework floor)
_ENTRY_POINTS: dict[int, tuple[object, str]] = {}


def entry_point(kernel, *example_args):
    """The compiled entry of numba ``kernel`` for the argument types of ``example_args``.

    The overload is loaded from numba's cache or compiled, exactly as the first call would. The
    returned callable takes arguments of those types only (a float where an int was typed is
    converted, not re-dispatched), so call it with the same kinds of values as the examples.
    """
    types = tuple(kernel.typeof_pyval(a) for a in example_args)
    compiled = kernel.compile(types)
    _ENTRY_POINTS[id(compiled)] = (compiled, kernel.__name__)
    return compiled


def kernel_name(obj) -> str | None:
    """The kernel's name if ``obj`` is an entry point returned by :func:`entry_point`, else None."""
    entry = _ENTRY_POINTS.get(id(obj))
    return entry[1] if entry is not None and entry[0] is obj else None
