"""The arithmetic of the classical RK4 step, shared by both simulators (the Drake path's FixedStepRK4Simulator
and the fast path's rk4_step), so that both combine the stages in the same order of operations."""

from ..runtime.jit import kernel


@kernel
def rk4_stage_state(x, k, h, out):
    """out = x + h k: the state at which the next RK4 stage is evaluated (h = dt/2 or dt)."""
    for i in range(x.shape[0]):
        out[i] = x[i] + h * k[i]


@kernel
def rk4_combine(x, k1, k2, k3, k4, dt, out):
    """out = x + dt/6 (k1 + 2 k2 + 2 k3 + k4) (out may be x). The fast path's rk4_step uses these two kernels
    too, so both paths combine the stages in the same order of operations."""
    for i in range(x.shape[0]):
        out[i] = x[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
