"""US Standard Atmosphere 1976 against the published tables (NOAA-S/T 76-1562).

Table values are kept as the printed strings so that their rounding (the number of
significant digits) is known: below 86 km, where the standard is closed form, the
model must round to the printed value (and be within 1e-4 relative); above 86 km,
where the standard integrates diffusion equations numerically, within 0.5 %.
"""

from decimal import Decimal

import numba
import numpy as np
import pytest

from nasp_drake.model.environment import _us76_upper
from nasp_drake.model.environment.atmosphere import (H_BASE, R0, US76State, us76, us76_full_kernel, us76_kernel,
                                                     us76_molecular_weight)

# Geometric altitude [km]: T [K], P [Pa], rho [kg/m^3], C_s [m/s] from the standard's
# Table I (SI, geometric altitude). None: not used (not sure enough of the printed value).
PUBLISHED_BELOW_86KM = {
    0.0: ("288.150", "1.01325e5", "1.2250", "340.29"),
    1.0: ("281.651", "8.9876e4", "1.1117", "336.43"),
    3.0: ("268.659", "7.0121e4", "9.0925e-1", "328.58"),
    5.0: ("255.676", "5.4048e4", "7.3643e-1", "320.55"),
    10.0: ("223.252", "2.6500e4", "4.1351e-1", "299.53"),
    20.0: ("216.650", "5.5293e3", "8.8910e-2", "295.07"),
    25.0: ("221.552", "2.5492e3", "4.0084e-2", "298.39"),
    30.0: ("226.509", "1.1970e3", "1.8410e-2", "301.71"),
    40.0: ("250.350", "2.8714e2", "3.9957e-3", "317.19"),
    50.0: ("270.650", "7.9779e1", "1.0269e-3", "329.80"),
    60.0: ("247.021", None, "3.0968e-4", "315.07"),
    70.0: ("219.585", "5.2209", "8.2829e-5", "297.06"),
    80.0: ("198.639", None, "1.8458e-5", "282.54"),
}

# 86 km and above: T [K], P [Pa], rho [kg/m^3] (Table I; rho printed to 4 digits there).
PUBLISHED_ABOVE_86KM = {
    86.0: ("186.87", "3.7338e-1", "6.958e-6"),
    90.0: ("186.87", "1.8359e-1", "3.416e-6"),
    100.0: ("195.08", "3.2011e-2", "5.604e-7"),
    110.0: ("240.00", "7.1042e-3", "9.708e-8"),
    120.0: ("360.00", "2.5382e-3", "2.222e-8"),
    150.0: ("634.39", "4.5422e-4", "2.076e-9"),
    200.0: ("854.56", "8.4736e-5", "2.541e-10"),
    300.0: ("976.01", "8.7704e-6", "1.916e-11"),
    400.0: ("995.83", "1.4518e-6", "2.803e-12"),
    500.0: ("999.24", "3.0236e-7", "5.215e-13"),
    600.0: ("999.85", "8.2130e-8", "1.137e-13"),
    700.0: ("999.97", "3.1908e-8", "3.070e-14"),
    800.0: ("999.99", "1.7036e-8", "1.136e-14"),
    900.0: ("1000.0", "1.0873e-8", "5.759e-15"),
    1000.0: ("1000.0", "7.5138e-9", "3.561e-15"),
}

# Table 4: geopotential base H_b [km'] -> (T_M,b [K], P_b [Pa]).
PUBLISHED_LAYER_BASES = {
    11.0: ("216.65", "22632.06"),
    20.0: ("216.65", "5474.889"),
    32.0: ("228.65", "868.0187"),
    47.0: ("270.65", "110.9063"),
    51.0: ("270.65", "66.93887"),
    71.0: ("214.65", "3.956420"),
}

# Number densities [m^-3] N2, O, O2, Ar, He, H (Table VIII of the standard).
PUBLISHED_NUMBER_DENSITY = {
    150.0: (3.124e16, 1.780e16, 2.750e15, 5.000e13, 2.106e13, 3.767e11),
    500.0: (2.592e11, 1.836e13, 4.607e9, 3.445e6, 3.215e12, 8.000e10),
    1000.0: (4.626e5, 9.562e9, 1.251e3, 2.188e-2, 4.850e11, 4.967e10),
}

K_BOLTZMANN = 1.380622e-23
N_AVOGADRO = 6.022169e26
R_STAR = 8.31432e3


def _half_unit_in_last_place(printed):
    """Half of one unit in the last printed digit of a table string, e.g. '1.2250' -> 5e-5."""
    exponent = Decimal(printed).as_tuple().exponent
    return 0.5 * 10.0**exponent


def _geometric(h_m):
    return R0 * h_m / (R0 - h_m)


@pytest.mark.parametrize("z_km", sorted(PUBLISHED_BELOW_86KM))
def test_below_86km_matches_published_table(z_km):
    state = us76(z_km * 1e3)
    for name, model, printed in zip(US76State._fields, state, PUBLISHED_BELOW_86KM[z_km]):
        if printed is None:
            continue
        table = float(printed)
        assert abs(model / table - 1.0) <= 1e-4, (z_km, name, model, printed)
        # The table is the model rounded to the printed digits (small slack for the last bit).
        assert abs(model - table) <= _half_unit_in_last_place(printed) * (1.0 + 1e-3), (z_km, name, model, printed)


@pytest.mark.parametrize("h_km", sorted(PUBLISHED_LAYER_BASES))
def test_layer_bases_match_table_4(h_km):
    t_printed, p_printed = PUBLISHED_LAYER_BASES[h_km]
    state = us76(_geometric(h_km * 1e3))
    # At these bases Z < 80 km, so T = T_M.
    assert abs(state.temperature - float(t_printed)) <= _half_unit_in_last_place(t_printed)
    assert abs(state.pressure - float(p_printed)) <= _half_unit_in_last_place(p_printed) * (1.0 + 1e-3)
    assert abs(state.pressure / float(p_printed) - 1.0) <= 1e-6


@pytest.mark.parametrize("z_km", sorted(PUBLISHED_ABOVE_86KM))
def test_above_86km_matches_published_table(z_km):
    state = us76(z_km * 1e3)
    t_printed, p_printed, rho_printed = PUBLISHED_ABOVE_86KM[z_km]
    # T is closed form (eqs 25-31): it rounds to the printed value.
    assert abs(state.temperature - float(t_printed)) <= _half_unit_in_last_place(t_printed) * (1.0 + 1e-3)
    assert abs(state.pressure / float(p_printed) - 1.0) <= 5e-3
    assert abs(state.density / float(rho_printed) - 1.0) <= 5e-3


@pytest.mark.parametrize("z_km", sorted(PUBLISHED_ABOVE_86KM))
def test_speed_of_sound_above_86km_uses_local_molecular_weight(z_km):
    t_printed, p_printed, rho_printed = (float(v) for v in PUBLISHED_ABOVE_86KM[z_km])
    # Mean molecular weight implied by the published row: M = rho N_A k T / P.
    m_table = rho_printed * N_AVOGADRO * K_BOLTZMANN * t_printed / p_printed
    assert us76_molecular_weight(z_km * 1e3) == pytest.approx(m_table, rel=5e-3)
    expected = np.sqrt(1.4 * R_STAR * t_printed / m_table)
    assert us76(z_km * 1e3).speed_of_sound == pytest.approx(expected, rel=5e-3)


def test_upper_table_matches_published_number_densities():
    with np.load(_us76_upper.TABLE_PATH) as data:
        n_1km = data["number_density_1km"]
    for z_km, published in PUBLISHED_NUMBER_DENSITY.items():
        model = n_1km[:, int(round(z_km - 86.0))]
        np.testing.assert_allclose(model, published, rtol=5e-3, err_msg=f"{z_km} km")


def test_committed_table_is_reproduced_by_its_generator():
    fresh = _us76_upper.build_table()
    with np.load(_us76_upper.TABLE_PATH) as data:
        assert float(data["z0"]) == fresh["z"][0]
        assert float(data["step"]) == fresh["z"][1] - fresh["z"][0]
        for name in ("lnp", "dlnp_l", "dlnp_r", "lnrho", "dlnrho_l", "dlnrho_r"):
            np.testing.assert_allclose(data[name], fresh[name], rtol=1e-8, atol=1e-12, err_msg=name)


# Where the formulas change: the geopotential layer bases (as geometric altitudes), the
# start of Table 8, the two parts of the standard, and every break of T(Z), K(Z), M and H.
JOINS_M = [_geometric(h) for h in H_BASE[1:7]] + [
    80e3, 91e3, 95e3, 97e3, 100e3, 110e3, 115e3, 120e3, 150e3, 500e3,
]


@pytest.mark.parametrize("z_m", JOINS_M)
def test_continuous_across_layer_joins(z_m):
    below = np.array(us76(z_m - 1e-6))
    above = np.array(us76(z_m + 1e-6))
    # 110 km: the standard's elliptical segment ends at 239.99973 K, not exactly 240 K.
    tol = 2e-6 if z_m == 110e3 else 1e-8
    np.testing.assert_allclose(above, below, rtol=tol)


def test_continuous_at_86km():
    below = np.array(us76(86e3 - 1e-6))
    above = np.array(us76(86e3))
    # The standard's 86 km number densities are rounded to 7 digits (n(O) to 2): P and
    # rho of its two parts meet to ~1e-5, T and C_s to ~5e-7.
    np.testing.assert_allclose(above[[0, 3]], below[[0, 3]], rtol=1e-6)
    np.testing.assert_allclose(above[[1, 2]], below[[1, 2]], rtol=2e-5)


def test_pressure_and_density_fall_monotonically():
    z = np.linspace(-5000.0, 1.0e6, 200001)
    state = us76(z)
    assert np.all(np.diff(state.pressure) < 0.0)
    assert np.all(np.diff(state.density) < 0.0)
    assert np.all(np.isfinite(state.speed_of_sound)) and np.all(state.speed_of_sound > 0.0)


def test_range_limits_are_accepted():
    low, high = us76(-5000.0), us76(1.0e6)
    assert low.temperature == pytest.approx(288.15 + 6.5e-3 * 5000.0 * R0 / (R0 - 5000.0), rel=1e-12)
    assert high.temperature == pytest.approx(1000.0, abs=1e-3)


@pytest.mark.parametrize("bad", [-5000.001, 1.0e6 + 1e-3, -1e7, np.inf, -np.inf, [0.0, 2.0e6]])
def test_out_of_range_raises_naming_the_range(bad):
    with pytest.raises(ValueError, match=r"\[-5000, 1000000\] m"):
        us76(bad)


@pytest.mark.parametrize("bad", [np.nan, [0.0, np.nan], np.full((2, 2), np.nan)])
def test_nan_raises(bad):
    with pytest.raises(ValueError, match="NaN"):
        us76(bad)


def test_scalar_input_gives_floats():
    for z in (0.0, 12, np.float32(90000.0), np.array(5000.0), np.int64(2)):
        state = us76(z)
        assert isinstance(state, US76State)
        assert all(type(v) is float for v in state)


def test_array_input_keeps_shape_and_matches_scalars():
    z = np.array([[0.0, 11000.0, 86000.0], [120000.0, 500000.0, 1.0e6]])
    state = us76(z)
    for values in state:
        assert isinstance(values, np.ndarray) and values.shape == z.shape
    for i, j in np.ndindex(z.shape):
        assert tuple(v[i, j] for v in state) == us76(float(z[i, j]))
    assert us76([1000.0, 2000.0]).pressure.shape == (2,)
    assert us76(np.empty(0)).density.shape == (0,)
    assert us76_molecular_weight(z).shape == z.shape


def test_kernel_is_callable_from_njit_code():
    @numba.njit
    def dynamic_pressure(altitude_m, speed):
        _, _, rho, _ = us76_kernel(altitude_m)
        return 0.5 * rho * speed * speed

    assert dynamic_pressure(30000.0, 1000.0) == pytest.approx(0.5 * us76(30000.0).density * 1.0e6, rel=1e-15)
    assert us76_kernel(120000.0) == tuple(us76(120000.0))
    t_k, p, rho, a, m = us76_full_kernel(0.0)
    assert m == 28.9644 and (t_k, p) == (288.15, 101325.0)
    with pytest.raises(ValueError):
        us76_kernel(-6000.0)
    with pytest.raises(ValueError):
        us76_kernel(np.nan)
