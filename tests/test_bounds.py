"""The torque-limited lower bound (experiments/bounds.py): its optimiser against known answers."""

import numpy as np
import pytest
import scipy.linalg

import controllers
from sidestick_env.base.linear import PlantModel
from sidestick_env.experiments import bounds

MODEL = PlantModel(J=0.0133, B=0.05, delay=0.05, dt=1e-3, torque_limit=6.75)
STEP = np.full(1000, 0.261)


def test_without_a_torque_limit_it_is_the_dead_time_only_optimum():
    free = bounds.torque_limited(MODEL, STEP, torque_limit=None, horizon=300)
    assert free["rms"] == pytest.approx(bounds.dead_time_only(MODEL, STEP), rel=1e-9)
    # y(k) = 0 for k <= d: 51 of 1000 samples at the full step
    assert free["rms"] == pytest.approx(100 * np.sqrt(51 / 1000), rel=1e-9)
    # with the limit it is tighter, and the solved horizon is the whole answer
    limited = bounds.torque_limited(MODEL, STEP, torque_limit=6.75, horizon=350)
    whole = bounds.torque_limited(MODEL, STEP, torque_limit=6.75, horizon=600)
    assert limited["rms"] > free["rms"] + 2.0
    assert limited["rms"] == pytest.approx(whole["rms"], rel=1e-6)
    assert limited["tail_error"] < 1e-6


def test_the_optimum_meets_the_optimality_conditions_of_an_independent_model():
    """The problem is convex, so the KKT conditions certify the optimum: rebuilt from
    python-control's ZOH impulse response (not ours), the gradient 2 M'(M v - r) is zero on
    the free inputs, <= 0 on those at +limit and >= 0 on those at -limit."""
    import control

    model = PlantModel(J=0.0133, B=0.05, delay=0.02, dt=1e-3, torque_limit=2.0)
    n = 300
    sys = control.c2d(control.tf([1.0], [model.J, model.B, 0.0]), model.dt, "zoh")
    _, h = control.impulse_response(sys, T=np.arange(n) * model.dt)
    h = np.asarray(h).ravel() * model.dt   # python-control's discrete impulse has area 1: 1/T_s
    h = np.concatenate([np.zeros(model.d), h])[:n]   # the delay
    M = scipy.linalg.toeplitz(h, np.zeros(n))
    r = np.full(n, 0.1)
    got = bounds.torque_limited(model, r, torque_limit=2.0)
    v = got["v"]
    e = M @ v - r
    assert got["rms"] == pytest.approx(100 / 0.1 * np.sqrt(e @ e / n), rel=1e-9)
    g = 2 * M.T @ e
    scale = np.max(np.abs(g))
    top, bottom = v >= 2.0 - 1e-9, v <= -2.0 + 1e-9
    free = ~(top | bottom)
    assert top.sum() > 5 and bottom.sum() > 5 and free.sum() > 5   # a genuinely bounded case
    assert np.max(np.abs(g[free])) < 1e-6 * scale
    assert np.all(g[top] <= 1e-6 * scale) and np.all(g[bottom] >= -1e-6 * scale)


def test_a_known_load_only_shifts_the_bounds():
    """Below the limit a known load is pre-compensated: the bound is the unloaded one."""
    w = np.where(np.arange(1000) >= 400, 0.5, 0.0)
    loaded = bounds.torque_limited(MODEL, STEP, w, torque_limit=6.75, horizon=350)
    assert loaded["rms"] == pytest.approx(
        bounds.torque_limited(MODEL, STEP, torque_limit=6.75, horizon=350)["rms"], rel=1e-9)


def test_a_linear_closed_loop_respects_it():
    """LQR and the aosmc on the exact linear model with the limit: RMS >= the bound."""
    dm = MODEL.discrete()
    bound = bounds.torque_limited(MODEL, STEP, torque_limit=MODEL.torque_limit, horizon=350)
    for name in ("lqr", "aosmc_bound"):
        policy = controllers.make(name)
        policy.reset(MODEL)
        x, queue, ys = np.zeros(2), [0.0] * dm.d, []
        for _ in range(1000):
            ys.append(x[0])
            u = float(policy(np.array([x[0], x[1], 0.261, 0.0]))[0])
            queue.append(max(-MODEL.torque_limit, min(MODEL.torque_limit, u)))
            x = dm.G @ x + dm.H[:, 0] * queue.pop(0)
        rms = 100 / 0.261 * np.sqrt(np.mean((0.261 - np.array(ys)) ** 2))
        assert rms >= bound["rms"], name


def test_bad_input_is_refused():
    with pytest.raises(ValueError, match="torque_limit"):
        bounds.torque_limited(MODEL, STEP, torque_limit=0.0)
    with pytest.raises(ValueError, match="horizon"):
        bounds.torque_limited(MODEL, STEP, torque_limit=1.0, horizon=5000)
