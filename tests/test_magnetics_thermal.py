"""The two-node thermal network: steady state and time constants against their analytic values,
the exact response against scipy's matrix exponential and an ODE solver, the 1 ms stepping, the
5-minute current."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.linalg import expm

from sidestick_env.base import assets
from sidestick_env.magnetics import ActuatorDesign
from sidestick_env.magnetics.thermal import ThermalNetwork, ThermalParameters, ThermalState


@pytest.fixture(scope="module")
def net():
    return ThermalNetwork.of(ActuatorDesign.load(assets.REFERENCE_DESIGN))


def test_parameters_come_from_the_design_and_the_stated_figures(net):
    d = ActuatorDesign.load(assets.REFERENCE_DESIGN)
    params = ThermalParameters()
    assert net.winding_capacity == pytest.approx(d.winding_heat_capacity)
    box = 2 * (d.box_length * d.box_height + d.box_length * d.box_depth
               + d.box_height * d.box_depth)
    assert net.structure_to_ambient == pytest.approx(params.surface_coefficient * box)
    assert net.winding_to_structure > params.mount_conductance  # plus the airgaps
    assert net.resistance_20 == pytest.approx(d.phase_resistance(20.0))
    assert net.resistance(140.0) == pytest.approx(d.phase_resistance(140.0), rel=1e-12)
    from sidestick_env.magnetics.closed_form import remanence

    assert net.kt_factor(120.0) == pytest.approx(remanence(d, 120.0) / remanence(d, 20.0),
                                                 rel=1e-12)
    assert net.kt_factor(120.0) < 1.0  # SmCo loses remanence as it heats
    with pytest.raises(ValueError, match="thermal: mount_conductance = -1 must be"):
        ThermalParameters(mount_conductance=-1)


def test_steady_state_and_time_constants_match_the_analytic_values(net):
    """Steady rise P (1/G_ws + 1/G_sa) and P / G_sa; time constants -1/lambda of the 2x2
    conductance matrix (from numpy's eigenvalues); the response after 50 slow time constants
    reaches the steady state."""
    g, h = net.winding_to_structure, net.structure_to_ambient
    cw, cs = net.winding_capacity, net.structure_capacity
    p = 12.0
    dw, ds = net.steady_state(p)
    assert dw == pytest.approx(p / g + p / h, rel=1e-12)
    assert ds == pytest.approx(p / h, rel=1e-12)
    a = np.array([[-g / cw, g / cw], [g / cs, -(g + h) / cs]])
    taus = sorted(-1 / np.linalg.eigvals(a).real)
    assert net.time_constants == pytest.approx(taus, rel=1e-12)
    w, s = net.response(50 * taus[1], (40.0, 40.0), 40.0, power=p)
    assert w - 40.0 == pytest.approx(dw, rel=1e-9) and s - 40.0 == pytest.approx(ds, rel=1e-9)
    print(f"\nreference network: time constants {taus[0]:.1f} s, {taus[1]:.1f} s; "
          f"{p:g} W settles +{dw:.1f} K (winding), +{ds:.1f} K (structure)")


def test_exact_response_matches_expm_and_an_ode_with_copper_r_of_t(net):
    """At constant power, against scipy's expm of the augmented system; at constant current,
    with R(T) in the losses, against a tight Runge-Kutta solution of the ODE."""
    g, h = net.winding_to_structure, net.structure_to_ambient
    cw, cs = net.winding_capacity, net.structure_capacity
    a = np.array([[-g / cw, g / cw], [g / cs, -(g + h) / cs]])
    aug = np.zeros((3, 3))
    aug[:2, :2] = a
    aug[0, 2] = 20.0 / cw
    x = expm(aug * 300.0) @ np.array([5.0, 2.0, 1.0])
    w, s = net.response(300.0, (55.0, 52.0), 50.0, power=20.0)
    assert (w, s) == pytest.approx((50.0 + x[0], 50.0 + x[1]), rel=1e-10)

    i, amb = 5.0, 55.0

    def rhs(_, y):
        p = net.joule_loss(i, y[0])
        return [(p - g * (y[0] - y[1])) / cw, (g * (y[0] - y[1]) - h * (y[1] - amb)) / cs]

    sol = solve_ivp(rhs, (0, 300.0), [amb, amb], rtol=1e-11, atol=1e-11, method="DOP853")
    exact = net.response(300.0, (amb, amb), amb, current=i)
    assert exact == pytest.approx(tuple(sol.y[:, -1]), abs=1e-6)


def test_stepping_at_1_ms_on_floats_follows_the_exact_response(net):
    """300 000 steps of 1 ms at a constant current, the losses at each step's start: within
    0.01 K of the exact constant-current response (R(T) lags one step); at constant power the
    discretisation is exact (to rounding)."""
    state = ThermalState(net, ambient=55.0)
    for _ in range(300_000):
        state.step_current(4.0, 1e-3)
    w, s = net.response(300.0, (55.0, 55.0), 55.0, current=4.0)
    assert state.winding == pytest.approx(w, abs=0.01)
    assert state.structure == pytest.approx(s, abs=0.01)
    assert isinstance(state.winding, float)
    powered = ThermalState(net, ambient=20.0, start=30.0)
    for _ in range(5000):
        powered.step(15.0, 1e-3)
    assert powered.winding == pytest.approx(net.response(5.0, (30.0, 30.0), 20.0, power=15.0)[0],
                                            abs=1e-9)
    with pytest.raises(ValueError, match="dt = 0.0 s must be finite and > 0"):
        powered.step(1.0, 0.0)


def test_hottest_current_reaches_the_binding_limit_exactly(net):
    """The 5-minute current brings the winding to 140 degC from the 55 degC soak (the magnets,
    at the structure's temperature, stay cooler); a tighter magnet limit binds instead; a
    little more current breaks the limit."""
    i5 = net.hottest_current(300.0, 55.0, 140.0, 165.0)
    w, s = net.response(300.0, (55.0, 55.0), 55.0, current=i5)
    assert w == pytest.approx(140.0, abs=1e-6) and s < 140.0
    assert net.response(300.0, (55.0, 55.0), 55.0, current=1.001 * i5)[0] > 140.0
    i_mag = net.hottest_current(300.0, 55.0, 140.0, 60.0)
    assert i_mag < i5
    assert net.response(300.0, (55.0, 55.0), 55.0, current=i_mag)[1] == pytest.approx(60.0,
                                                                                    abs=1e-6)
    assert net.hottest_current(300.0, 150.0, 140.0) == 0.0
    with pytest.raises(ValueError, match="give either current or power"):
        net.response(1.0, (20.0, 20.0), 20.0)
    assert math.isfinite(net.response(300.0, (55.0, 55.0), 55.0, current=1e4)[0])  # runaway
