"""Trim (thesis section 6.2.3): INDI canard below Mach 0.9, INDI thrust vectoring above."""

import math


from ..runtime.jit import kernel


@kernel
def trim_increment(pitch_acceleration0, pitch_inertia, pitch_effectiveness):
    """Delta u = I_yy (dM_y/du)^-1 (0 - qdot0) (eqs 6.35, 6.40): cancel the natural pitch acceleration.

    Zero when there is no effectiveness (no dynamic pressure, engine off).
    """
    if abs(pitch_effectiveness) < 1e-9:
        return 0.0
    return -pitch_inertia * pitch_acceleration0 / pitch_effectiveness


@kernel
def tvc_pitch_effectiveness(thrust, elevation, x_cg, cot_aft_of_mrc):
    """dM_y/d eps of the thrust moment (exact form of the linearised eq 6.39): (x_cg - x_cot) T cos(eps).

    The centre of thrust lies aft of the c.g., so a positive elevation (thrust tilted up) pitches
    the nose down.
    """
    return tvc_pitch_effectiveness_cos(thrust, math.cos(elevation), x_cg, cot_aft_of_mrc)


@kernel
def tvc_pitch_effectiveness_cos(thrust, cos_elevation, x_cg, cot_aft_of_mrc):
    """:func:`tvc_pitch_effectiveness` given the cosine of the elevation."""
    return (x_cg - cot_aft_of_mrc) * thrust * cos_elevation


@kernel
def allocated_elevon_trim_moment(moment, thrust, thrust_arm, dynamic_pressure, s_ref, c_ref, elevon_cm_delta,
                                 elevon_drag_k, elevon_trim_max):
    """Share of a trim moment [N m] given to the elevons, the rest to the thrust vector (robust law 6, issue 12).

    Minimises thrust cosine loss plus elevon trim drag, T (1 - cos eps) + q S k delta^2, subject to
    the moment balance M_T + M_e = ``moment``, with eps = M_T / (T l) (l = ``thrust_arm``) and
    delta = M_e / (q S c Cm_delta) (``elevon_cm_delta``: both elevons together, per rad, lift transfer
    included). To second order, T eps^2 / 2 + q S k delta^2 = a M_T^2 + b M_e^2 with a = 1 / (2 T l^2),
    b = k / (q S c^2 Cm_delta^2), whose minimum is M_e = moment a / (a + b). Priority to control: the
    elevons' trim deflection is capped at ``elevon_trim_max`` so the rate loop keeps its authority; the
    thrust vector takes the rest (and its own rate and position limits act as anti-windup in the
    stage). Zero (all to the thrust vector, the thesis) where either has no effectiveness.
    """
    qsc = dynamic_pressure * s_ref * c_ref * elevon_cm_delta
    if thrust <= 0.0 or abs(thrust_arm) < 1e-9 or abs(qsc) < 1e-9 or elevon_drag_k < 0.0:
        return 0.0
    a = 1.0 / (2.0 * thrust * thrust_arm * thrust_arm)
    b = elevon_drag_k / (dynamic_pressure * s_ref * c_ref * c_ref * elevon_cm_delta * elevon_cm_delta)
    share = moment * a / (a + b)
    cap = abs(qsc) * elevon_trim_max
    return min(max(share, -cap), cap)
