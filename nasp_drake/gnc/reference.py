"""Reference trajectory of thesis sections 5.3 and 7.1.4: flight-path angle, angle of attack and heading.

Three commanded curves, all functions of altitude h [m]:

* flight-path angle gamma(h) from take-off to the pull-up altitude: a cubic Hermite
  spline (eq 7.8) through six nodes gamma_1..6 at the altitudes 0, 10, 20, 30, 40 km and
  the pull-up altitude (Table 5.1; the last node moves with the pull-up altitude, a
  decision variable in [40, 60] km, Table 5.7);
* angle of attack alpha(h) from the pull-up to the engine cut-off altitude: the same
  spline through three nodes alpha_1..3 at the pull-up altitude, 60 km and the cut-off
  altitude (Fig. 5.13, Table 5.7). What is commanded outside that band (alpha = 0 in the
  coast) is phase logic, not part of this curve;
* heading chi(h, latitude) until the pull-up altitude: the launch-azimuth relation for an
  inclination i_target + Delta_i(h), with Delta_i the sigmoid of eqs 5.26-5.28 (eq 5.29,
  then eq 5.25 to the ground-relative heading).

Outside its node range each spline holds its end value. The node derivatives depend on
the decision vector only: compute them once (:func:`hermite_node_derivatives_kernel`
fills an array) and evaluate the spline cheaply per step (:func:`hermite_eval`).

Node derivatives (eqs 7.9-7.12), with delta_left / delta_right the secant slopes of the
intervals to the left / right of node k (the thesis's delta_k / delta_k+1):

* weighted (eqs 7.9-7.11). As printed, both branches of eq 7.9 (and of eq 7.10) carry the
  same condition, a typo. The evident intent, implemented here: when both slopes have the
  same sign, s = the slope of smaller magnitude and d = (s + (delta_left + delta_right)/2)/2
  (that is 3/4 s + 1/4 of the other slope); when the signs are opposite or either slope is
  zero, d = 0 (eq 7.11). Equal slopes give d = slope, so linear data are reproduced exactly.
  Between weighted (or end) nodes the derivative stays inside the Fritsch-Carlson box
  d/secant in [0, 3], so the spline is monotone wherever the data are, as long as adjacent
  slopes differ by at most a factor 9 (d/secant = 3/4 + ratio/4 on the flatter interval,
  <= 1 on the steeper one); beyond that it can overshoot slightly, as the thesis's rule does.
* unweighted (eq 7.12), used at the flight-path-angle nodes whose value is below 5 deg
  (the thesis: the weighting let the reference turn negative and the vehicle oscillate
  about that altitude). Read with the same left/right slopes as eq 7.9:
  d = delta_left if both slopes are positive, d = delta_right if both are negative, else 0.
  Either way d is the slope of the interval towards the lower neighbour, so on that
  interval the spline leaves the node along its own secant and cannot dip below the lower
  node. The printed "<= 0" for the negative branch would give d = delta_right != 0 when
  delta_left = 0 (a bump above a flat segment); a zero slope gives d = 0 here, as in eq 7.11.
* end nodes have one slope only; they take it (the missing neighbour is treated as having
  the same slope, which is what both rules then return). The spline leaves the end node
  along the secant of the end interval.
* coincident nodes (pull-up altitude exactly 40 km, or exactly 60 km for the alpha curve)
  are allowed: the zero-width interval has slope 0 (so both nodes get d = 0), the curve
  jumps there and the later node holds from its altitude on.

Heading law. Eqs 5.15, 5.24 and 5.29 print chi_inertial = asin(sin i / cos delta). The
behaviour the thesis reports is that of the standard launch-azimuth relation
sin chi_inertial = cos i / cos delta: a deviation Delta_i0 = +45 deg (i = 90 deg) launches
almost due north and -45 deg (i = 0) almost due east (Fig. 8.19), and the law fails once
the latitude exceeds the commanded inclination (section 8.3.3). The two forms agree at
i = 45 deg, the target inclination, so the printed form is a typo that the longitudinal
results could not reveal. This module uses cos i (:func:`inertial_heading_for_inclination`,
:func:`ground_heading_for_inclination_cos_i`); ``flight_state.ground_heading_for_inclination``
implements the printed sin i and is reused here with the complementary angle
(sin(pi/2 - i) = cos i), so eq 5.25 and its clipping have one definition.
Where |latitude| exceeds the commanded inclination there is no solution; the ratio is
clipped to 1 (chi_inertial = 90 deg, the heading at the orbit's highest latitude), which
is the known weak spot of the thesis method (the 772 kg payload of the +2 h launch).
Northbound (ascending) branch only, as in the thesis.

Inclination deviation (eqs 5.26-5.28). Eq 5.26 as printed,
Delta_i = (1 - 1/(1 + x^r/(1 + x^r))^(-b)) Delta_i0, does not pass through Delta_i0/2 at
x_1/2 and puts the exponent outside the wrong bracket. The curve it describes (value
Delta_i0 at take-off, 0 at the pull-up altitude, exactly Delta_i0/2 at x_1/2, steepness b)
is the logistic in the log-odds of x^r:

    f(x) = 1 / (1 + (x^r / (1 - x^r))^(-b)),   Delta_i = (1 - f(x)) Delta_i0,
    r = -log 2 / log x_1/2   (eq 5.28, so x_1/2^r = 1/2),   x = h / h_pull_up (eq 5.27),

evaluated as f = u^b / (u^b + (1 - u)^b), u = x^r, which is exact and finite at x = 0
(f = 0) and x = 1 (f = 1); x is clipped to [0, 1]. With b > 0 the deviation decays from
Delta_i0 to 0. Table 5.9 / 8.12 list b in [2, 5], Table 8.14 lists b in [-5, -2]: the
same steepnesses under the opposite sign convention (the exponent written as +b), since
a negative b in the form above would grow the deviation from 0 at take-off to Delta_i0 at
the pull-up, the opposite of what the thesis describes ("ensures the deviation is zero
before the guidance module is turned off"). The kernel therefore uses |b|, so both tables'
values give the decaying curve. b = 0 gives the constant Delta_i0 / 2.
"""

import math
from typing import NamedTuple

import numpy as np
from numba import njit

from ..runtime.jit import kernel

from ..model.environment.earth import OMEGA_EARTH, R_EARTH_MEAN
from ..model.flight_state import ground_heading_for_inclination
from ..model.mission import TARGET_INCLINATION_RAD, TARGET_SPEED_MS

#: Eq 7.12 replaces the weighted derivative at flight-path-angle nodes below this value [rad].
GAMMA_UNWEIGHTED_BELOW = math.radians(5.0)
#: Flight-path-angle node altitudes below the pull-up node [m] (Table 5.1: 0, 10, 20, 30, 40 km).
GAMMA_FIXED_NODE_ALTITUDES = (0.0, 10.0e3, 20.0e3, 30.0e3, 40.0e3)
#: Altitude of the middle angle-of-attack node [m] (Table 5.1 node 7 / Fig. 5.13: 60 km).
ALPHA_MIDDLE_NODE_ALTITUDE = 60.0e3
#: Target orbit of Table 5.10: 120 km circular; its circular speed enters eq 5.25 [m/s].
TARGET_CIRCULAR_SPEED = TARGET_SPEED_MS  # = orbit.circular_speed at the mission's radius, eq 5.21
#: Speed of the Earth's surface at the equator, V_E of eq 5.25 [m/s].
EQUATORIAL_SURFACE_SPEED = OMEGA_EARTH * R_EARTH_MEAN


# ---------------------------------------------------------------- kernels: Hermite spline (section 7.1.4)


@kernel
def _secant(x, y, k):
    """Slope of the interval [x_k, x_k+1]; 0 for a zero-width interval (coincident nodes)."""
    width = x[k + 1] - x[k]
    if width <= 0.0:
        return 0.0
    return (y[k + 1] - y[k]) / width


@kernel
def weighted_node_derivative(delta_left, delta_right):
    """Weighted node derivative of eqs 7.9-7.11 (typo of eqs 7.9/7.10 resolved: module docstring).

    Same sign: d = (s + (delta_left + delta_right) / 2) / 2, s the slope of smaller magnitude;
    opposite signs or a zero slope: d = 0 (eq 7.11).
    """
    if delta_left > 0.0 and delta_right > 0.0:
        smaller = delta_left if delta_left < delta_right else delta_right
    elif delta_left < 0.0 and delta_right < 0.0:
        smaller = delta_left if delta_left > delta_right else delta_right
    else:
        return 0.0
    return 0.5 * (smaller + 0.5 * (delta_left + delta_right))


@kernel
def unweighted_node_derivative(delta_left, delta_right):
    """Unweighted node derivative of eq 7.12: the slope towards the lower neighbour.

    delta_left if both slopes are positive, delta_right if both are negative, else 0
    (a zero slope gives 0, as in eq 7.11; see the module docstring).
    """
    if delta_left > 0.0 and delta_right > 0.0:
        return delta_left
    if delta_left < 0.0 and delta_right < 0.0:
        return delta_right
    return 0.0


@kernel
def hermite_node_derivatives_kernel(x, y, unweighted_below, out):
    """Fill out[0:n] with the node derivatives dy/dx of eqs 7.9-7.12 for nodes (x, y).

    x must be non-decreasing (coincident nodes allowed, module docstring). A node whose
    value y_k < ``unweighted_below`` uses eq 7.12, the others eqs 7.9-7.11; pass -inf to
    weight every node (angle of attack), GAMMA_UNWEIGHTED_BELOW for the flight-path angle.
    End nodes take their one-sided slope. A single node gets 0.
    """
    n = x.shape[0]
    if n == 1:
        out[0] = 0.0
        return
    for k in range(n):
        if k == 0:
            delta_left = _secant(x, y, np.intp(0))  # typed: one compiled _secant
            delta_right = delta_left
        elif k == n - 1:
            delta_left = _secant(x, y, n - 2)
            delta_right = delta_left
        else:
            delta_left = _secant(x, y, k - 1)
            delta_right = _secant(x, y, k)
        if y[k] < unweighted_below:
            out[k] = unweighted_node_derivative(delta_left, delta_right)
        else:
            out[k] = weighted_node_derivative(delta_left, delta_right)


@njit(cache=True)
def hermite_node_derivatives(x, y, unweighted_below):
    """Node derivatives (new array) of eqs 7.9-7.12; see :func:`hermite_node_derivatives_kernel`."""
    out = np.empty(x.shape[0])
    hermite_node_derivatives_kernel(x, y, unweighted_below, out)
    return out


@kernel
def hermite_eval(x_nodes, y_nodes, d_nodes, x):
    """Cubic Hermite spline of eq 7.8 at x; holds the end values outside [x_0, x_n-1].

    On [x_i, x_i+1], with w = x_i+1 - x_i and t = (x - x_i) / w, eq 7.8 reads
    p = y_i (1 + 2t)(1 - t)^2 + y_i+1 (3 - 2t) t^2 + d_i w t (1 - t)^2 - d_i+1 w (1 - t) t^2.
    At a coincident node the later node applies from its abscissa on.
    """
    n = x_nodes.shape[0]
    if x < x_nodes[0]:
        return y_nodes[0]
    if x >= x_nodes[n - 1]:
        return y_nodes[n - 1]
    i = 0
    while x >= x_nodes[i + 1]:
        i += 1
    width = x_nodes[i + 1] - x_nodes[i]
    t = (x - x_nodes[i]) / width
    s = 1.0 - t
    return (
        y_nodes[i] * (1.0 + 2.0 * t) * s * s
        + y_nodes[i + 1] * (3.0 - 2.0 * t) * t * t
        + d_nodes[i] * width * t * s * s
        - d_nodes[i + 1] * width * s * t * t
    )


@kernel
def hermite_eval_array(x_nodes, y_nodes, d_nodes, xs, out):
    """Fill out[:] with :func:`hermite_eval` at each of xs."""
    for j in range(xs.shape[0]):
        out[j] = hermite_eval(x_nodes, y_nodes, d_nodes, xs[j])


# ---------------------------------------------------------------- kernels: the two reference curves


@kernel
def gamma_node_altitudes_kernel(fixed_altitudes, pull_up_altitude, out):
    """Fill out with the flight-path-angle node altitudes [m]: ``fixed_altitudes`` then the pull-up altitude."""
    m = fixed_altitudes.shape[0]
    for k in range(m):
        out[k] = fixed_altitudes[k]
    out[m] = pull_up_altitude


@kernel
def alpha_node_altitudes_kernel(pull_up_altitude, middle_altitude, cutoff_altitude, out):
    """Fill out[0:3] with the angle-of-attack node altitudes [m]: pull-up, 60 km, engine cut-off."""
    out[0] = pull_up_altitude
    out[1] = middle_altitude
    out[2] = cutoff_altitude


@kernel
def gamma_node_derivatives_kernel(altitude_nodes, gamma_nodes, out):
    """Fill out with d gamma / dh [rad/m] at the nodes: eqs 7.9-7.11, eq 7.12 below 5 deg."""
    hermite_node_derivatives_kernel(altitude_nodes, gamma_nodes, GAMMA_UNWEIGHTED_BELOW, out)


@kernel
def alpha_node_derivatives_kernel(altitude_nodes, alpha_nodes, out):
    """Fill out with d alpha / dh [rad/m] at the nodes: weighted everywhere (eqs 7.9-7.11)."""
    hermite_node_derivatives_kernel(altitude_nodes, alpha_nodes, -math.inf, out)


@kernel
def gamma_reference(altitude, altitude_nodes, gamma_nodes, gamma_derivatives):
    """Reference flight-path angle [rad] at ``altitude`` [m] (eq 7.8 over the Table 5.1 nodes)."""
    return hermite_eval(altitude_nodes, gamma_nodes, gamma_derivatives, altitude)


@kernel
def alpha_reference(altitude, altitude_nodes, alpha_nodes, alpha_derivatives):
    """Reference angle of attack [rad] at ``altitude`` [m] (eq 7.8, pull-up to cut-off nodes)."""
    return hermite_eval(altitude_nodes, alpha_nodes, alpha_derivatives, altitude)


# ---------------------------------------------------------------- kernels: heading (eqs 5.24-5.29)


@kernel
def inclination_deviation(altitude, pull_up_altitude, initial_deviation, steepness, half_point):
    """Deviation Delta_i [rad] from the target inclination at ``altitude`` (eqs 5.26-5.28, corrected).

    x = clip(h / h_pull_up, 0, 1) (eq 5.27), r = -log 2 / log x_1/2 (eq 5.28), u = x^r,
    f = u^|b| / (u^|b| + (1 - u)^|b|)  (= 1 / (1 + (u / (1 - u))^(-|b|))),
    Delta_i = (1 - f) Delta_i0: Delta_i0 at x = 0, Delta_i0 / 2 at x = x_1/2, 0 at x = 1.
    ``half_point`` = x_1/2 in (0, 1); ``steepness`` = b, sign ignored (module docstring).
    """
    x = altitude / pull_up_altitude
    if x <= 0.0:
        return initial_deviation
    if x >= 1.0:
        return 0.0
    r = -math.log(2.0) / math.log(half_point)
    u = x**r
    b = abs(steepness)
    rising = u**b
    falling = (1.0 - u) ** b
    return falling / (rising + falling) * initial_deviation


@kernel
def inertial_heading_for_inclination(inclination, latitude):
    """Inertial heading [rad] from north into ``inclination`` at ``latitude`` (eqs 5.24/5.29 corrected).

    chi_inertial = asin(cos i / cos delta), the standard launch-azimuth relation (the thesis
    prints sin i; module docstring), northbound branch. The ratio is clipped to [-1, 1]:
    where |delta| > i there is no solution and chi_inertial = 90 deg is returned.
    """
    ratio = math.cos(inclination) / math.cos(latitude)
    ratio = min(1.0, max(-1.0, ratio))
    return math.asin(ratio)


@kernel
def ground_heading_for_inclination_cos_i(inclination, latitude, inertial_speed, equatorial_surface_speed):
    """Ground-relative heading [rad] for ``inclination`` with the standard relation (eqs 5.24-5.25).

    chi_inertial = asin(cos i / cos delta) (clipped), then eq 5.25:
    chi = atan2(V sin chi_inertial - V_E cos delta, V cos chi_inertial).
    Differs from ``flight_state.ground_heading_for_inclination`` (eqs 5.15-5.16 as printed,
    sin i) everywhere except i = 45 deg; it calls that kernel with pi/2 - i.
    """
    complementary = 0.5 * math.pi - inclination  # sin(pi/2 - i) = cos i
    return ground_heading_for_inclination(complementary, latitude, inertial_speed, equatorial_surface_speed)


@kernel
def commanded_inclination(altitude, target_inclination, pull_up_altitude, initial_deviation, steepness, half_point):
    """Commanded inclination i_target + Delta_i(h) [rad] (eq 5.29 argument)."""
    deviation = inclination_deviation(altitude, pull_up_altitude, initial_deviation, steepness, half_point)
    return target_inclination + deviation


@kernel
def commanded_heading(
    altitude,
    latitude,
    target_inclination,
    pull_up_altitude,
    initial_deviation,
    steepness,
    half_point,
    inertial_speed=TARGET_CIRCULAR_SPEED,
    equatorial_surface_speed=EQUATORIAL_SURFACE_SPEED,
):
    """Reference ground-relative heading [rad from north, pi/2 = east] below the pull-up (eqs 5.25-5.29).

    chi_inertial = asin(cos(i_target + Delta_i(h)) / cos delta) (eq 5.29 with cos, clipped),
    then eq 5.25 with V = ``inertial_speed`` (the target orbit's circular speed, as in the
    thesis) and V_E = ``equatorial_surface_speed``. ``initial_deviation`` = 0 gives the
    eq 5.24 heading for the target inclination.
    """
    inclination = commanded_inclination(
        altitude, target_inclination, pull_up_altitude, initial_deviation, steepness, half_point
    )
    return ground_heading_for_inclination_cos_i(inclination, latitude, inertial_speed, equatorial_surface_speed)


# ---------------------------------------------------------------- friendly API


def _as_nodes(values, name):
    arr = np.ascontiguousarray(values, dtype=float)
    if arr.ndim != 1 or arr.size == 0:
        raise ValueError(f"{name} must be a non-empty 1-D sequence, got shape {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite, got {arr}")
    return arr


class ReferenceTrajectory(NamedTuple):
    """Nodes and node derivatives of the reference curves of one decision vector (SI units, radians).

    Build it with :func:`reference_trajectory`; the arrays are what the kernels take.
    """

    gamma_altitudes: np.ndarray  # [m] flight-path-angle node altitudes, last = pull-up
    gamma_values: np.ndarray  # [rad] gamma_1..6
    gamma_derivatives: np.ndarray  # [rad/m] eqs 7.9-7.12
    alpha_altitudes: np.ndarray  # [m] pull-up, 60 km, engine cut-off
    alpha_values: np.ndarray  # [rad] alpha_1..3
    alpha_derivatives: np.ndarray  # [rad/m] eqs 7.9-7.11
    pull_up_altitude: float  # [m]
    cutoff_altitude: float  # [m]

    def gamma(self, altitude) -> float:
        """Reference flight-path angle [rad] at ``altitude`` [m]."""
        return float(gamma_reference(float(altitude), self.gamma_altitudes, self.gamma_values, self.gamma_derivatives))

    def alpha(self, altitude) -> float:
        """Reference angle of attack [rad] at ``altitude`` [m]."""
        return float(alpha_reference(float(altitude), self.alpha_altitudes, self.alpha_values, self.alpha_derivatives))


def reference_trajectory(
    gamma_values,
    alpha_values,
    pull_up_altitude,
    cutoff_altitude,
    gamma_fixed_altitudes=GAMMA_FIXED_NODE_ALTITUDES,
    alpha_middle_altitude=ALPHA_MIDDLE_NODE_ALTITUDE,
) -> ReferenceTrajectory:
    """Reference curves from node values [rad] and the pull-up / cut-off altitudes [m] (Tables 5.1, 5.7).

    ``gamma_values`` has one value per fixed altitude plus one at the pull-up altitude (6 by
    default); ``alpha_values`` has 3 (pull-up, ``alpha_middle_altitude``, cut-off).
    Raises ValueError if the node altitudes are not non-decreasing.
    """
    fixed = _as_nodes(gamma_fixed_altitudes, "gamma_fixed_altitudes")
    gamma = _as_nodes(gamma_values, "gamma_values")
    alpha = _as_nodes(alpha_values, "alpha_values")
    if gamma.size != fixed.size + 1:
        raise ValueError(f"expected {fixed.size + 1} flight-path-angle nodes, got {gamma.size}")
    if alpha.size != 3:
        raise ValueError(f"expected 3 angle-of-attack nodes, got {alpha.size}")
    gamma_h = np.empty(gamma.size)
    gamma_node_altitudes_kernel(fixed, float(pull_up_altitude), gamma_h)
    alpha_h = np.empty(3)
    alpha_node_altitudes_kernel(float(pull_up_altitude), float(alpha_middle_altitude), float(cutoff_altitude), alpha_h)
    for name, h in (("flight-path-angle", gamma_h), ("angle-of-attack", alpha_h)):
        if np.any(np.diff(h) < 0.0):
            raise ValueError(f"{name} node altitudes must be non-decreasing, got {h}")
    gamma_d = np.empty(gamma.size)
    gamma_node_derivatives_kernel(gamma_h, gamma, gamma_d)
    alpha_d = np.empty(3)
    alpha_node_derivatives_kernel(alpha_h, alpha, alpha_d)
    return ReferenceTrajectory(
        gamma_h, gamma, gamma_d, alpha_h, alpha, alpha_d, float(pull_up_altitude), float(cutoff_altitude)
    )


class HeadingLaw(NamedTuple):
    """Parameters of the heading law of eqs 5.24-5.29 (SI units, radians)."""

    target_inclination: float = TARGET_INCLINATION_RAD  # [rad] Table 5.10
    pull_up_altitude: float = 50.0e3  # [m] where Delta_i reaches 0 (decision variable, [40, 60] km)
    initial_deviation: float = 0.0  # [rad] Delta_i0, Table 5.9: [-45, 45] deg
    steepness: float = 2.0  # [-] b, Table 5.9: [2, 5] (Table 8.14's negative values accepted)
    half_point: float = 0.5  # [-] x_1/2, Table 5.9: [0.1, 0.9]
    inertial_speed: float = TARGET_CIRCULAR_SPEED  # [m/s] V_circ of eq 5.25
    equatorial_surface_speed: float = EQUATORIAL_SURFACE_SPEED  # [m/s] V_E of eq 5.25

    def deviation(self, altitude) -> float:
        """Delta_i [rad] at ``altitude`` [m] (eqs 5.26-5.28)."""
        self._check()
        return float(
            inclination_deviation(
                float(altitude), self.pull_up_altitude, self.initial_deviation, self.steepness, self.half_point
            )
        )

    def heading(self, altitude, latitude) -> float:
        """Commanded ground-relative heading [rad] at ``altitude`` [m] and geocentric ``latitude`` [rad]."""
        self._check()
        return float(
            commanded_heading(
                float(altitude),
                float(latitude),
                self.target_inclination,
                self.pull_up_altitude,
                self.initial_deviation,
                self.steepness,
                self.half_point,
                self.inertial_speed,
                self.equatorial_surface_speed,
            )
        )

    def _check(self):
        if not 0.0 < self.half_point < 1.0:
            raise ValueError(f"half_point x_1/2 must lie in (0, 1), got {self.half_point}")
        if not self.pull_up_altitude > 0.0:
            raise ValueError(f"pull_up_altitude must be positive, got {self.pull_up_altitude}")


__all__ = [
    "ALPHA_MIDDLE_NODE_ALTITUDE",
    "EQUATORIAL_SURFACE_SPEED",
    "GAMMA_FIXED_NODE_ALTITUDES",
    "GAMMA_UNWEIGHTED_BELOW",
    "TARGET_CIRCULAR_SPEED",
    "HeadingLaw",
    "ReferenceTrajectory",
    "alpha_node_altitudes_kernel",
    "alpha_node_derivatives_kernel",
    "alpha_reference",
    "commanded_heading",
    "commanded_inclination",
    "gamma_node_altitudes_kernel",
    "gamma_node_derivatives_kernel",
    "gamma_reference",
    "ground_heading_for_inclination_cos_i",
    "hermite_eval",
    "hermite_eval_array",
    "hermite_node_derivatives",
    "hermite_node_derivatives_kernel",
    "inclination_deviation",
    "inertial_heading_for_inclination",
    "reference_trajectory",
    "unweighted_node_derivative",
    "weighted_node_derivative",
]
