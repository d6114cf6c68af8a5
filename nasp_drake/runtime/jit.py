"""The decorator of the hot-loop kernels: compiled without numba's reference counting.

numba counts references to every array a compiled function touches: each array argument, each
array taken out of a named tuple (the vehicle bundle holds 18) and each slice is increfed and
decrefed around calls that LLVM does not inline. In the kernels of one RK4 step that is several
hundred atomic counter updates (measured: 2.6 us of a 2.6 us ``vehicle_loads`` call was mostly
``NRT_incref``/``NRT_decref``; the same table lookup took 437 ns with the counts and 157 ns
without).

A kernel decorated with :data:`kernel` is compiled with numba's runtime (NRT) disabled, which
is sound because of two rules its body must keep:

1. it allocates nothing (no ``np.empty``, ``copy``, array arithmetic, ``np.linalg``): numba
   refuses to compile an allocation without the runtime, so a break of this rule is a compile
   error, not a silent bug;
2. it returns no array (scalars, tuples of scalars or nothing): an array handed back to a caller
   compiled with the runtime would be decrefed there without the matching incref.
   ``tests/test_kernel_rules.py`` checks the source of every such kernel and the compiled signatures the Drake
   systems use.

The arrays it works on are owned by its caller (scratch allocated once per run by a function
compiled with the runtime), so they outlive the call. Kernels that allocate (scratch factories,
the simulators' set-up, array-returning conveniences) keep ``@njit(cache=True)``.

``_nrt`` is numba's own (underscore) option of the CPU target; its name is kept in this one place.

Calling convention (issue 27). numba passes a named tuple of arrays to a function it does not inline
member by member: the 18-array vehicle bundle is about 160 machine words, the table point, the scratch
bundles as many again, and every call of a kernel that takes them stores them all to the stack (in the
``plant_step`` call tree: about 5,300 stack moves against 1,400 floating-point instructions). A
:data:`kernel` is therefore compiled with ``forceinline`` (numba's option for LLVM's ``alwaysinline``):
LLVM inlines it into its callers, so the arrays a call reads are those of the caller and nothing is
copied. This is LLVM-level inlining of the lowered function, not numba's ``inline="always"`` (which
re-types and re-lowers the callee at every call site and tripled the first run's compile time).

An :data:`entry_kernel` (same rules) is compiled as a function of its own: the loops and the
once-per-step stages (``plant_step``, ``gnc_update``) whose one call per step costs nothing next to
their bodies, and which would otherwise be optimised again inside every caller.

A :data:`flat_kernel` (same rules) has one call site below the loops: numba inlines its body into the
caller before compiling (numba's ``inline="always"``), so no library of its own is compiled and
optimised again in every library above it. Every kernel is a :class:`KernelDispatcher`: named in
compiled code it is its twin compiled without numba's CPython wrapper. docs/speed.md, "The first run
at 326b0f8's compile time", has the measurements.
"""

import types as _pytypes

import numpy as np
from numba import njit
from numba import types as _nbtypes
from numba.core.registry import CPUDispatcher

#: njit options of the hot kernels (see the module docstring)
KERNEL_OPTIONS = {"cache": True, "_nrt": False, "forceinline": True, "no_cfunc_wrapper": True}
#: njit options of the kernels compiled as functions of their own (entry points, once-per-step stages)
ENTRY_KERNEL_OPTIONS = {"cache": True, "_nrt": False, "no_cfunc_wrapper": True}
#: njit options of the kernels numba inlines into their callers before compiling (no library of their own)
FLAT_KERNEL_OPTIONS = {**KERNEL_OPTIONS, "inline": "always"}
#: suffix of the qualified name of a kernel's twin for compiled callers (its own entries in numba's cache)
CALLEE_SUFFIX = "__callee"


def typed_slots(*slots):
    """The slot numbers as numpy integers (``np.intp``) for module constants that compiled code passes to kernels.
    numba types a Python ``int`` constant passed by a compiled caller as ``Literal[int]`` and compiles the callee
    once per distinct value; typed slots give one compilation for all of them (docs/speed.md, "Writing a hot
    kernel"). Unpack as ``A, B, SIZE = typed_slots(*range(3))``."""
    return tuple(np.intp(s) for s in slots)


class KernelDispatcher(CPUDispatcher):
    """A kernel's dispatcher: called from Python it compiles as any ``njit`` function, with numba's CPython
    wrapper (the code that unboxes each argument, over 1,000 lines of LLVM IR for a kernel that takes the
    18-array vehicle bundle); named in compiled code it is typed as its *twin*, the same function compiled
    without that wrapper, which compiled callers never use. The twin is what the hot loop links: the first run
    compiles no wrapper for the kernels below the loops (docs/speed.md, "The first run at 326b0f8's compile
    time"). The twin has its own entries in numba's cache (qualified name + :data:`CALLEE_SUFFIX`), so neither
    version is ever loaded for the other. A dispatcher rebuilt by unpickling has no twin and is typed as
    itself."""

    @property
    def _numba_type_(self):
        return _nbtypes.Dispatcher(getattr(self, "callee", self))

    def recompile(self):
        super().recompile()
        if hasattr(self, "callee"):
            self.callee.recompile()


def _make_kernel_decorator(options):
    def decorate(py_func):
        dispatcher = njit(**options)(py_func)
        dispatcher.__class__ = KernelDispatcher
        twin = _pytypes.FunctionType(py_func.__code__, py_func.__globals__, py_func.__name__, py_func.__defaults__,
                                     py_func.__closure__)
        twin.__qualname__ = py_func.__qualname__ + CALLEE_SUFFIX
        twin.__module__, twin.__doc__ = py_func.__module__, py_func.__doc__
        dispatcher.callee = njit(**options, no_cpython_wrapper=True)(twin)
        return dispatcher
    return decorate


#: decorator: ``@kernel`` on a module-level function that allocates nothing and returns no array
kernel = _make_kernel_decorator(KERNEL_OPTIONS)
#: decorator: ``@entry_kernel``, the same rules, not inlined into its callers
entry_kernel = _make_kernel_decorator(ENTRY_KERNEL_OPTIONS)
#: decorator: ``@flat_kernel``, the same rules, for a kernel with one call site below the hot loop: numba
#: inlines its body into the caller before compiling, so it is never compiled as a library of its own there
flat_kernel = _make_kernel_decorator(FLAT_KERNEL_OPTIONS)


@kernel
def copy_into(dst, src):
    """dst[:] = src for 1-D arrays of one length (an array-to-slice assignment needs the runtime: numba may copy
    the source first in case the two overlap)."""
    for i in range(src.shape[0]):
        dst[i] = src[i]


@kernel
def copy_into_row(dst, row, offset, src):
    """dst[row, offset:offset + len(src)] = src."""
    for i in range(src.shape[0]):
        dst[row, offset + i] = src[i]
