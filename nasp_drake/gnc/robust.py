"""The robust pitch loop (issue 12): small laws that keep the vehicle under control, on plain floats.

Selected by ``GncSettings.control_law = "robust"`` (the default; slot layout.G_CONTROL_LAW); with
``"thesis"`` the stage kernels of gnc.chain run the laws of thesis chapter 6 unchanged. Why each law
exists, from the failure mechanisms measured on the thesis laws (docs/control_robustness.md):

1. **Surface-lift hedge** (:func:`hedged_flight_path_rate`). The alpha INDI of eq 6.21b inverts the
   measured flight-path rate gammadot0, which contains the lift of the elevons' *current*
   deflection. The alpha and pitch-rate loops turn each degree of alpha error into about 28 deg of
   elevon, whose lift feeds the next alpha command: a loop of gain
   (CL_delta / Cm_delta) I_yy K_q K_alpha / (q S c CL_alpha) ~ 0.8 at 32 kPa that grows as 1/q, and
   diverges (1.1-1.3 s oscillation) near the pull-up. Pseudo-control hedging (Johnson & Calise): the
   outer loop must not see the response of the inner loop's pseudo-control, so the elevon lift is
   removed from gammadot0 before the inversion. The flight path still feels that lift; the gamma
   loop (K_gamma) absorbs the small steady part, which the thrust-vector trim keeps near zero.
2. **Dynamic-pressure scheduling** (:func:`q_scheduled_gain`) of the alpha gain: the residual
   coupling (elevon effectiveness against lift effectiveness) still scales as 1/q, so K_alpha is
   scaled by q / q_ref below q_ref (floored) to hold the loop gain below about 1/2 of the measured
   critical value wherever the hedge is imperfect (table interpolation, drag and thrust coupling).
3. **Alpha reference limiter** (:func:`limited_alpha_command`). The command handed to the body-rate
   NDI never lies more than ``max_error`` from the current angle of attack, in the ascent as well as
   at the phase switch to the pull-up (where the thesis steps alpha to the first pull-up node and
   the thrust vector saturates within seconds). With the first-order alpha loop (K_alpha) this is a
   rate-limited reference model (at most K_alpha max_error rad/s) that needs no memory, so the
   Drake systems and the fast path keep the same state. It also stops the INDI's large increments
   at low q (small CL_alpha q S / (m V)) from driving alpha into the Table 5.11 limits.
4. **Thrust-vector saturation hedge** (:func:`saturation_hedged_alpha`). When the thrust vector sits
   at its limit the pitch moment is no longer trimmed; moving alpha further in the direction that
   grows the untrimmed moment loses the vehicle (thesis Fig 9.29). The alpha command is then held
   at the current alpha in that direction (anti-windup of the outer loop), and released as soon as
   the thrust vector leaves the limit, or the elevons regain authority. (Its switch at the threshold is
   what still moves the payload of neighbouring decisions by steps of about 2 kg; a hold blended over a
   band below the threshold removed them on some lines but lost a launch-window ascent that the switch
   keeps: a smooth hold needs its own design and test campaign.)
5. **Neutral surfaces in the coast** (:func:`neutral_surface`). The thesis commands only the RCS after
   the cut-off and leaves the elevons and rudder at their last deflection (seen: -9 deg); an ascent
   that falls back meets the rising q with that deflection and ends on an alpha limit instead of on
   its energy. The surfaces are driven back to zero at the deflection rate limit.
6. **Trim allocation** (trim.allocated_elevon_trim_moment): the trim moment is split between the
   thrust vector and the elevons to minimise thrust cosine loss plus elevon trim drag.
7. **Minimum pull-up speed** (:func:`pull_up_allowed`), the recommendation of thesis chapter 9: the
   pull-up waits until the inertial speed can carry the vehicle to 120 km. Until then the ascent
   law keeps following gamma_6 along the dynamic-pressure / heat-flux speed limit, so the vehicle
   climbs slowly while it accelerates. An ascent that pulls up too slow reaches an apogee below
   120 km and falls back into the atmosphere at several hundred kPa, where no 10 Hz control holds
   it (the Table 5.11 alpha limit ends it); one that cannot reach the speed burns to its empty mass
   instead, an ending on energy. The example vector pulls up at 7.67 km/s (inertial) and reaches
   orbit; moved 1 km lower it pulls up at 7.56 km/s and falls back: the default is 7.65 km/s.
   For a near-horizontal ellipse from 48 km to 120 km the perigee speed is 7.90 km/s; the thrust
   during the pull-up supplies the difference.

The lateral laws (8-12), from the failures of thesis Table 8.9 with the lateral parameters of Table 8.12
(before them 121 of 128 Sobol vectors ended on an alpha limit, against 4 of the same 128 flown
longitudinally; docs/control_robustness.md):

8. **Side-force hedge in the bank NDI** (:func:`hedged_side_force`). Eq 6.48 inverts the side force,
   which holds the rudder's (and elevons') side force of the *current* deflection. The rate INDI moves
   the rudder to make yaw moment; its side force changes the bank command by
   q S CY_delta / (m (g - V^2/r)) per radian of rudder: 3.8 deg per deg at Mach 12.5, 25 kPa,
   3.99 km/s. That loop (rudder -> side force -> bank command -> roll/yaw rates -> rudder) has a gain
   above one: a 1.4 s oscillation of rudder and bank command grows from 1080 s until the rudder
   saturates and the sideslip diverges (seen: 25 deg at 1097 s). As in law 1 the pseudo-control's own
   force is removed from what the outer loop inverts; the airframe's sideslip side force stays in.
9. **Bank reference limiter** (:func:`limited_bank_command`): |sigma_cmd| <= ``bank_limit`` and
   |sigma_cmd - sigma| <= ``bank_error_max`` (1 deg: with K_bank = 2 1/s a bank rate of at most
   2 deg/s). The NDI bank law answers a heading error with a bank of about
   atan(K_chi V dchi / (g - V^2/r)): 222 deg per deg of heading error at 4 km/s, ~1000 at 6.7 km/s,
   since the vertical force it must leave shrinks to zero at orbital speed. Any step of the heading
   reference (the hand-over of law 10, the vertex) then commands a bank step of tens of degrees, which
   the roll INDI answers with the elevons the pitch trim already needs.
10. **Vertex hand-over only where the heading law is ill-conditioned** (:func:`near_latitude_vertex`).
    The thesis-law guard hands over to wings level where the inertial heading is within 10 deg of
    east, which also holds at the equator for any commanded inclination below 10 deg
    (delta_i0 near -45 deg): there chi_I = 90 deg - i exactly and the law is well conditioned, and
    leaving the band stepped the reference by 10 deg (seen: bank command 77 deg at 85 s, then loss
    of control at 93 s). The condition is now the sensitivity d chi_I / d lat = tan(lat) tan(chi_I)
    (5.5 rad/rad, what the 10 deg band gives for the 45 deg target near its vertex).
11. **Heading reference on the flown branch** (:func:`ground_heading_on_branch`): eq 5.29 has only
    the northbound branch, so a vehicle that has passed its vertex (a long cruise) is asked to turn
    back north by 20 deg; the southbound branch meets the northbound one at the vertex.
12. **Bank within the lift margin** (:func:`lift_bank_limit`): banking while holding the vertical
    lift needs L / cos(sigma); the bank is limited to what the lift at the usable alpha
    (alpha_max - the ascent's alpha error of law 3) can carry, and to the current bank when law 4
    holds alpha (pitch trim spent: thrust vector at its limit and the elevons beyond 60 %). Seen
    without it: cruising at Mach 12.5, 44.6 km, thrust vector at 25 deg and elevons at -13.8 deg, a
    heading error of 0.08 deg asked for a 20 deg bank (law 9's gain at 4.4 km/s), alpha rose to hold
    the vertical lift and diverged (13.6 deg at 3004 s); with it the run ends on time. The hold can
    release and re-engage as the elevons cross 60 %; the 1 deg step of law 9 keeps the bank from
    jumping meanwhile (with 5 deg the Table 8.13 centre, heading guidance on, lost control at 1792 s).
13. **Cut-off inside the step** (:func:`cutoff_fraction`). The thesis cuts the engine at the first update
    instant above the cut-off altitude, so the cut-off moves in whole 0.1 s steps as a decision parameter
    changes: the propellant and the energy of the ascent jump with it (measured on a launch-window selection:
    teeth of 1-4 kg in payload and 20-110 m in apogee between decisions 1e-4 of the range apart), which no local
    optimiser can work on. In the update before the crossing the equivalence ratio is scaled by the share of
    the coming period flown below the cut-off altitude, (h_cut - h) / (hdot dt) clipped to [0, 1], so the
    engine's last impulse, and with it the payload and the apogee, move continuously with the decision.
14. **Computed minimum pull-up speed** (:func:`minimum_pull_up_speed`, :func:`pull_up_lift_impulse`,
    :func:`cannot_reach_pull_up`; ``GncSettings.pull_up_rule = "energy"``), the recommendation of thesis
    section 10.2 (after the pull-up the vehicle follows "a somewhat parabolic path"; with the drag of the last two
    phases neglected the minimum speed follows from it). Seen with law 7 on 1,000 points of Table 8.9 + 8.12:
    361 ascents end on the time limit and 290 on the empty mass, most of them cruising below the pull-up altitude
    or short of the constant 7.65 km/s; 123 of 150 traced never pull up at all. From the pull-up on the vehicle
    flies an unpowered-like arc: the engine's thrust and the drag roughly cancel (the speed at cut-off is the
    pull-up speed +0-100 m/s), so energy and angular momentum are kept, except for the pull-up lift, which does
    no work but turns the velocity upward. Climbing out of an exponential atmosphere (scale height H) at the
    pull-up angle of attack, the lift adds the vertical kinetic energy
    ``(V sin gamma_e)^2 - (V sin gamma)^2 = 2 Lambda = 2 q S CL(alpha_pu) H / m`` (integral of L/m dh with
    q = q0 exp(-dh / H)); the Kepler arc from radius r with that climb reaches r_t = r_E + 120 km when
    ``V^2 (1 - rho^2 cos^2 gamma) + 2 rho^2 Lambda >= 2 mu (1/r - 1/r_t)``, rho = r / r_t, i.e. the minimum
    pull-up speed ``V_min^2 = (2 mu (1/r - 1/r_t) - 2 rho^2 Lambda) / (1 - rho^2 cos^2 gamma)`` (inertial speed and
    flight-path angle). Without lift and level it is the perigee speed of the ellipse from r to r_t
    (2 mu r_t / (r (r + r_t)): 7.90 km/s at 50 km); the lift at 35 kPa and alpha 2.6 deg lowers it by ~150 m/s.
    Checked against the traced pull-ups: predicted exit angle 1.5-1.8 deg against 1.7-1.9 deg measured at the
    cut-off. The pull-up begins at or above ``pull_up_altitude_min`` (the decision's pull-up altitude then only
    places the first alpha node), and an ascent that, at its speed gain over the last ``pull_up_check_period``,
    would meet V_min only after ``pull_up_horizon`` (the Table 5.11 time limit) ends at once on
    ``cannot_reach_target`` instead of cruising on to the time limit or its empty mass.
15. **Throttle inverted along the engine table** (model.vehicle.bundle.engine_phi_for_ct, in
    chain.stage_throttle_core). Eq 6.19a steps the equivalence ratio by (nu_V - Vdot0) / (dG_V/dphi) with the
    engine's *local* slope dC_T/dphi, but C_T(phi) has a kink at stoichiometric (phi = 1): at Mach 10 the
    slope is 10.7 m^2 below it and 1.8 m^2 above. An ascent that meets its speed limit at phi = 1.14 was
    sent to phi = 0.30 (six times the cut it needed), then back to 1.06, 0.43, 1.03 ... for 0.6-1.8 s, with
    the thrust vector following the thrust's moment between 7.5 and 11.5 deg (seen on three of the four
    launch-window selections). The C_T increment the law asks for is instead inverted exactly along the
    table's piecewise-linear phi axis at the current Mach and q; within one segment this is eq 6.19a itself.
    The axial-load bound is inverted the same way.
16. **Pull-up switch inside the step** (chain.phase_switch_share, chain.blend_next_phase). The pull-up begins at the
    first update above the pull-up altitude with law 7's speed reached, so the switch (the alpha command's
    step to the pull-up node, the gains of eq 6.50b, the pull-up's deflection step limit) moves in whole
    0.1 s periods as a decision changes: steps of about 1 kg of payload and 45-50 m of apogee margin between
    neighbouring decisions. In the last ascent update before the switch its instant is located inside the
    coming period (tau: the later of the altitude crossing from the climb rate and the speed crossing from
    the model's acceleration at the held commands) and the update's commands are those of the ascent chain
    moved by 1 - tau / period toward those of the pull-up chain from the same held commands: the time
    average of the two command histories over the period, to first order.
"""

import math

from ..runtime.jit import kernel


@kernel
def hedged_flight_path_rate(gammadot0, surface_lift, mass, speed, bank):
    """gammadot0 less the contribution of the control surfaces' current lift [rad/s] (hedge 1).

    ``surface_lift`` [N] is q S (CL_elevon_left(delta_l) + CL_elevon_right(delta_r)); its part in the
    vertical plane is L cos(bank), so its flight-path rate is L cos(bank) / (m V) (eq 6.12b).
    """
    return gammadot0 - surface_lift * math.cos(bank) / (mass * max(speed, 1e-6))


@kernel
def q_scheduled_gain(gain, dynamic_pressure, q_ref, floor):
    """gain * clip(q / q_ref, floor, 1) (scheduling 2); the full gain when q_ref <= 0."""
    if q_ref <= 0.0:
        return gain
    return gain * min(max(dynamic_pressure / q_ref, floor), 1.0)


@kernel
def limited_alpha_command(alpha, alpha_target, max_error):
    """alpha + clip(alpha_target - alpha, -max_error, max_error) (reference limiter 3)."""
    return alpha + min(max(alpha_target - alpha, -max_error), max_error)


@kernel
def saturation_hedged_alpha(alpha, alpha_cmd, elevation, elevation_limit, margin, dcm_dalpha_sign, elevon,
                            elevon_spent):
    """Alpha command with the outer loop's anti-windup at thrust-vector saturation (hedge 4).

    ``elevation`` is the thrust elevation after this instant's trim; ``dcm_dalpha_sign`` the sign of
    d(M_y natural)/d alpha (+1: alpha up pitches the nose up). A positive elevation pitches the nose
    down (trim.tvc_pitch_effectiveness), so at +limit the vehicle lacks nose-down moment and an alpha
    change that adds nose-up moment (sign(d alpha) = dcm_dalpha_sign) is held; at -limit the opposite.
    The elevons (mean deflection ``elevon``) carry the rest of the trim through the rate INDI, so the
    alpha command is held only once they too are spent (|elevon| >= ``elevon_spent``): holding it at
    the first thrust-vector saturation would cancel the pull-up (seen: alpha 1.3 instead of 3.4 deg,
    the ascent falls back from 100 km).
    """
    if abs(elevation) < elevation_limit - margin or abs(elevon) < elevon_spent:
        return alpha_cmd
    step = alpha_cmd - alpha
    lacking = 1.0 if elevation > 0.0 else -1.0  # +1: nose-up moment in excess
    if step * dcm_dalpha_sign * lacking > 0.0:
        return alpha
    return alpha_cmd


@kernel
def natural_pitch_moment_slope(cm_plus, cm_minus, delta_alpha, cl_alpha, alpha, x_cg, c_ref):
    """d(M_y / (q S))/d alpha [m/rad] of the basic airframe about the c.g., lift transfer included.

    M_y = q S c Cm - x_cg F_z with F_z ~ -q S CL cos(alpha) (aerodynamics.aero_forces_moments), so
    dM_y/dalpha / (q S) = c dCm/dalpha + x_cg CL_alpha cos(alpha); dCm/dalpha by the central
    difference (cm_plus - cm_minus) / (2 delta_alpha) of the tabulated Cm.
    """
    return c_ref * (cm_plus - cm_minus) / (2.0 * delta_alpha) + x_cg * cl_alpha * math.cos(alpha)


@kernel
def neutral_surface(deflection, max_step):
    """Deflection one update closer to zero, by at most ``max_step`` (robust law 5)."""
    return deflection - min(max(deflection, -max_step), max_step)


@kernel
def pull_up_allowed(inertial_speed, speed_min):
    """True when the inertial speed [m/s] has reached the minimum pull-up speed (robust law 7)."""
    return inertial_speed >= speed_min


@kernel
def hedged_side_force(side, surface_side_force):
    """The side-like force less that of the control surfaces' current deflections [N] (robust law 8)."""
    return side - surface_side_force


@kernel
def limited_bank_command(bank, bank_target, bank_limit, max_error):
    """Bank command within +-bank_limit and at most ``max_error`` from the current bank (robust law 9)."""
    target = min(max(bank_target, -bank_limit), bank_limit)
    return bank + min(max(target - bank, -max_error), max_error)


@kernel
def near_latitude_vertex(inclination, latitude, max_sensitivity):
    """True where the reference heading for ``inclination`` is ill-conditioned in latitude (robust law 10).

    chi_I = asin(cos i / cos lat) (eq 5.29) has d chi_I / d lat = tan(lat) tan(chi_I); beyond
    ``max_sensitivity`` (or past the vertex, |cos i / cos lat| >= 1) the heading law hands over.
    """
    ratio = abs(math.cos(inclination) / math.cos(latitude))
    if ratio >= 1.0:
        return True
    return abs(math.tan(latitude)) * ratio / math.sqrt(1.0 - ratio * ratio) > max_sensitivity


@kernel
def ground_heading_on_branch(inclination, latitude, southbound, inertial_speed, equatorial_surface_speed):
    """Reference ground heading for ``inclination`` on the branch the vehicle flies (robust law 11).

    Eqs 5.24-5.25 as gnc.reference.ground_heading_for_inclination_cos_i (northbound:
    chi_I = asin(cos i / cos lat)); ``southbound`` (north velocity < 0, past the vertex) takes
    chi_I = pi - asin(cos i / cos lat). The two branches meet at the vertex (chi_I = 90 deg), so the
    reference stays continuous through it instead of stepping back to the northbound heading.
    """
    ratio = math.sin(0.5 * math.pi - inclination) / math.cos(latitude)
    ratio = min(1.0, max(-1.0, ratio))
    chi_inertial = math.asin(ratio)
    if southbound:
        chi_inertial = math.pi - chi_inertial
    east = inertial_speed * math.sin(chi_inertial) - equatorial_surface_speed * math.cos(latitude)
    north = inertial_speed * math.cos(chi_inertial)
    return math.atan2(east, north)


@kernel
def lift_bank_limit(bank, lift, lift_slope, alpha, alpha_allowed, bank_limit):
    """Largest bank [rad] at which the current vertical lift can still be held (robust law 12).

    Banking to sigma with the vertical lift L cos(bank) kept needs the lift L cos(bank) / cos(sigma);
    the most lift the vehicle can make is L + dL/dalpha max(alpha_allowed - alpha, 0) (``lift_slope``
    = q S CL_alpha [N/rad]), so cos(sigma_max) = L cos(bank) / (L + dL/dalpha (alpha_allowed - alpha)).
    With alpha_allowed = alpha (no more alpha: pitch authority spent) sigma_max = |bank|: the bank may
    shrink, not grow. No limit beyond ``bank_limit`` when the vertical lift is not positive.
    """
    vertical = lift * math.cos(bank)
    if vertical <= 0.0:
        return bank_limit
    available = lift + lift_slope * max(alpha_allowed - alpha, 0.0)
    if available <= vertical:
        return min(abs(bank), bank_limit)
    return min(math.acos(vertical / available), bank_limit)


@kernel
def cutoff_fraction(altitude, climb_rate, cutoff_altitude, period):
    """Share [0, 1] of the coming update period flown below the cut-off altitude at the current climb rate
    (robust law 13): 1 when the crossing lies beyond the period (or the vehicle is not climbing), 0 at it."""
    if climb_rate <= 0.0 or period <= 0.0:
        return 1.0
    share = (cutoff_altitude - altitude) / (climb_rate * period)
    return min(max(share, 0.0), 1.0)


#: lift slope and zero-lift angle of the basic airframe above Mach 15 (TM-102610 CL table, tables/CL_basic.csv:
#: CL = -0.0005 at 0 deg and 0.0316 at 4 deg at Mach 20, 0.0312 at Mach 24.2, 0.0326 at Mach 15) [1/rad], [rad]
HYPERSONIC_LIFT_SLOPE = (0.031606 + 0.0005) / math.radians(4.0)
HYPERSONIC_ZERO_LIFT_ALPHA = math.radians(0.0005 / 0.008027)
#: specific gas constant of air [J/(kg K)] (US76): the scale height H = R T / g of the isothermal layer
AIR_GAS_CONSTANT = 287.05


@kernel
def pull_up_lift_impulse(dynamic_pressure, s_ref, alpha_pull_up, temperature, gravity, mass):
    """2 Lambda = 2 q S CL(alpha_pull_up) H / m [m^2/s^2], H = R T / g (robust law 14).

    The vertical kinetic energy per unit mass that the lift at the pull-up angle of attack adds while the vehicle
    climbs out of the atmosphere: the integral of L / m over altitude with q = q0 exp(-(h - h0) / H). No lift, no
    impulse, below the zero-lift angle.
    """
    lift_coefficient = max(HYPERSONIC_LIFT_SLOPE * (alpha_pull_up - HYPERSONIC_ZERO_LIFT_ALPHA), 0.0)
    scale_height = AIR_GAS_CONSTANT * temperature / max(gravity, 1e-6)
    return 2.0 * dynamic_pressure * s_ref * lift_coefficient * scale_height / max(mass, 1e-6)


@kernel
def minimum_pull_up_speed(radius, target_radius, mu, flight_path_angle, lift_impulse):
    """Smallest inertial speed [m/s] from which the pull-up and its coast reach ``target_radius`` (robust law 14).

    Kepler arc (energy and angular momentum kept from the pull-up on) with the vertical kinetic energy
    ``lift_impulse`` (2 Lambda, :func:`pull_up_lift_impulse`) added:
    V_min^2 = (2 mu (1/r - 1/r_t) - rho^2 2 Lambda) / (1 - rho^2 cos^2 gamma), rho = r / r_t; 0 at or above r_t or
    where the lift alone would do.
    """
    if radius >= target_radius:
        return 0.0
    rho2 = (radius / target_radius) ** 2
    need = 2.0 * mu * (1.0 / radius - 1.0 / target_radius) - rho2 * lift_impulse
    if need <= 0.0:
        return 0.0
    cg = math.cos(flight_path_angle)
    return math.sqrt(need / (1.0 - rho2 * cg * cg))


@kernel
def cannot_reach_pull_up(deficit, deficit_before, period, time, horizon):
    """True when a speed ``deficit`` [m/s] (V_min - V) that shrank from ``deficit_before`` over the last ``period``
    [s] would, at that rate, close only after ``horizon`` [s] (robust law 14's progress check)."""
    if deficit <= 0.0:
        return False
    rate = (deficit_before - deficit) / period
    return rate * (horizon - time) < deficit
