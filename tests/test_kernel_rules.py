"""The two rules of the kernels compiled without reference counting (nasp_drake.runtime.jit), and that they are the hot loop.

Rule 1 (no allocation) is numba's own check: an allocation fails to compile without the runtime
(asserted below, so a numba release that stopped checking would be noticed). Rule 2 (no array
returned) is checked on the source of every ``@kernel`` function and on the compiled signature of
every kernel entry point the Drake systems use.
"""

import ast
import importlib
import pkgutil
from pathlib import Path

import numpy as np
import pytest
from numba import core, njit

import nasp_drake
from nasp_drake.runtime import jit

PACKAGE = Path(nasp_drake.__file__).resolve().parent


def _kernel_functions():
    """(module path, function node) of every module-level function decorated with @kernel, @entry_kernel or
    @flat_kernel."""
    out = []
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in tree.body:
            if isinstance(node, ast.FunctionDef) and any(ast.unparse(d) in ("kernel", "entry_kernel", "flat_kernel")
                                                                for d in node.decorator_list):
                out.append((path.relative_to(PACKAGE.parent), node))
    return out


def test_the_private_numba_option_is_named_in_one_place():
    users = [str(p.relative_to(PACKAGE.parent)) for p in PACKAGE.rglob("*.py") if "_nrt" in p.read_text(encoding="utf-8")]
    assert users == ["nasp_drake/runtime/jit.py"]
    assert jit.KERNEL_OPTIONS == {"cache": True, "_nrt": False, "forceinline": True, "no_cfunc_wrapper": True}
    assert jit.ENTRY_KERNEL_OPTIONS == {"cache": True, "_nrt": False, "no_cfunc_wrapper": True}
    assert jit.FLAT_KERNEL_OPTIONS == {**jit.KERNEL_OPTIONS, "inline": "always"}


def test_a_kernel_is_its_wrapperless_twin_in_compiled_code():
    """Called from Python a kernel runs with numba's CPython wrapper; named in compiled code it is typed as its
    twin, compiled without one, cached under its own name; both do the same."""
    from numba import types

    kernel = jit.copy_into_row
    assert isinstance(kernel, jit.KernelDispatcher)
    assert kernel._numba_type_ == types.Dispatcher(kernel.callee)
    assert kernel.callee.targetoptions["no_cpython_wrapper"] is True
    assert "no_cpython_wrapper" not in kernel.targetoptions
    assert kernel.callee.py_func.__qualname__ == kernel.py_func.__qualname__ + jit.CALLEE_SUFFIX
    assert kernel.callee.py_func.__code__ is kernel.py_func.__code__

    @njit
    def compiled_caller(dst, row, offset, src):
        kernel(dst, row, offset, src)

    src = np.array([1.5, -2.0, 3.25])
    from_python, from_compiled = np.zeros((2, 5)), np.zeros((2, 5))
    kernel(from_python, 1, 2, src)
    compiled_caller(from_compiled, 1, 2, src)
    assert from_python.tolist() == [[0.0] * 5, [0.0, 0.0, 1.5, -2.0, 3.25]]
    assert np.array_equal(from_python, from_compiled)
    assert len(kernel.callee.signatures) == 1


def test_typed_slots_are_numpy_integers_of_the_same_values():
    """A Python int constant reaches a kernel as Literal[int] (one compilation per value); a typed slot as int64."""
    from numba import typeof

    slots = jit.typed_slots(*range(0, 9, 3))
    assert slots == (0, 3, 6) and all(isinstance(s, np.intp) for s in slots)
    assert str(typeof(slots[1])) == "int64"
    from nasp_drake.gnc import chain
    from nasp_drake.model.vehicle import bundle
    assert isinstance(chain.T_BETA, np.intp) and chain.T_BETA == 15 and chain.T_TAN_LATITUDE == 20
    assert isinstance(bundle.SC_DCM_DALPHA, np.intp) and bundle.SC_SIZE == 15 and bundle.MEMO_SIZE == 12


def test_hot_loop_functions_are_kernels():
    names = {(str(p), n.name) for p, n in _kernel_functions()}
    for expected in [("nasp_drake/simulation/fast.py", "closed_loop_steps"), ("nasp_drake/simulation/fast.py", "rk4_step"),
                     ("nasp_drake/gnc/chain.py", "gnc_update"), ("nasp_drake/model/vehicle/model.py", "vehicle_loads"),
                     ("nasp_drake/gnc/attitude.py", "indi_increment_into")]:
        assert expected in names
    assert len(names) > 80


def test_kernels_return_no_argument_array():
    """A kernel returns scalars, tuples of them or nothing. Returning one of its arrays (an indexed parameter, a
    slice or an attribute such as ``ev.fs``) would hand a caller compiled with the runtime a reference it never
    counted. A parameter that the body never indexes is a scalar and may be returned (a clamp's ``previous``)."""
    offenders = []
    for path, node in _kernel_functions():
        params = {a.arg for a in node.args.args}
        indexed = {sub.value.id for sub in ast.walk(node) if isinstance(sub, ast.Subscript)
                   and isinstance(sub.value, ast.Name)}
        for sub in ast.walk(node):
            if isinstance(sub, ast.Return) and sub.value is not None:
                for v in (sub.value.elts if isinstance(sub.value, ast.Tuple) else [sub.value]):
                    array_like = (isinstance(v, ast.Name) and v.id in params and v.id in indexed) or isinstance(
                        v, ast.Attribute) or (isinstance(v, ast.Subscript) and isinstance(v.slice, ast.Slice))
                    if array_like:
                        offenders.append(f"{path}:{sub.lineno} {node.name} returns {ast.unparse(v)}")
    assert offenders == []


def test_an_allocating_kernel_does_not_compile():
    @njit(**{**jit.KERNEL_OPTIONS, "cache": False})
    def allocates(n):
        return np.zeros(n).sum()

    with pytest.raises(Exception):
        allocates(3)


def test_kernel_entry_points_of_the_drake_systems_return_no_array():
    from nasp_drake.simulation.builders import build_ascent_diagram
    from nasp_drake.gnc.decision import nominal_decision
    from nasp_drake.gnc.settings import GncSettings
    from nasp_drake.model.vehicle.data import cached_vehicle
    from nasp_drake.model.vehicle.tables import DEFAULT_TABLE_DIR

    vehicle = cached_vehicle(DEFAULT_TABLE_DIR)
    build_ascent_diagram(vehicle, vehicle.params(0.0), nominal_decision().gnc(GncSettings()))
    seen = 0
    for info in pkgutil.walk_packages(nasp_drake.__path__, "nasp_drake."):
        module = importlib.import_module(info.name)
        for obj in vars(module).values():
            if isinstance(obj, core.registry.CPUDispatcher) and obj.targetoptions.get("_nrt") is False:
                for sig in obj.nopython_signatures:
                    seen += 1
                    assert "Array" not in str(sig.return_type), (obj.py_func.__qualname__, sig.return_type)
    assert seen > 0
