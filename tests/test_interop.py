"""python-control interop: PlantModel.to_control against the env's open-loop motion."""

import control
import numpy as np
import pytest

from sidestick_env import PlantModel, SidestickEnv

U0, N = 0.05, 300   # N m held from t = 0, periods: 0.13 rad by 0.3 s, off the stops


@pytest.fixture(scope="module")
def open_loop():
    """The env's angle and rate under a constant demand, sample k at t_k, and its model."""
    env = SidestickEnv("nominal_step")
    env.reset(seed=0)
    angle, rate = [0.0], [0.0]
    for _ in range(N):
        *_, info = env.step(np.array([U0]))
        angle.append(info["angle"][0])
        rate.append(info["rate"][0])
    return env.nominal_model(), np.array(angle), np.array(rate)


def response(system, model):
    t = np.arange(N + 1) * model.dt
    return control.forced_response(system, t, np.full(N + 1, U0)).outputs


@pytest.mark.parametrize("discrete, delay, tol_angle, tol_rate", [
    (True, "augmented", 0.002, 0.005),   # exact delay: the torque map's ripple and current loop
    (True, "pade", 0.002, 0.02),         # Pade: the rate is off around the delay's end
    (False, "pade", 0.002, 0.02),
])
def test_to_control_step_response_matches_the_env(open_loop, discrete, delay, tol_angle,
                                                  tol_rate):
    model, angle, rate = open_loop
    system = model.to_control(discrete=discrete, delay=delay)
    assert isinstance(system, control.StateSpace)
    assert system.isdtime(strict=True) == discrete
    assert system.input_labels == ["pitch_torque"]
    assert system.output_labels == ["pitch_angle", "pitch_rate"]
    y = response(system, model)
    assert np.max(np.abs(y[0] - angle)) <= tol_angle * np.max(np.abs(angle))
    assert np.max(np.abs(y[1] - rate)) <= tol_rate * np.max(np.abs(rate))
    # nothing moves before the delay has passed (the Pade approximant leaks a little)
    d = model.d
    assert np.max(np.abs(angle[:d + 1])) == 0.0
    assert np.max(np.abs(y[0][:d + 1])) <= 1e-3 * np.max(np.abs(angle))


def test_the_delay_free_model_does_not_match(open_loop):
    """The comparison can fail: without the delay the response is 0.05 s early."""
    model, angle, _ = open_loop
    y = response(model.to_control(discrete=True, delay=None), model)
    assert np.max(np.abs(y[0] - angle)) > 0.2 * np.max(np.abs(angle))


def test_augmented_states_are_the_delay_line():
    model = PlantModel(J=0.0133, B=0.05, delay=0.003, dt=1e-3, torque_limit=6.75)
    system = model.to_control(discrete=True, delay="augmented")
    assert system.nstates == 2 + model.d
    dm = model.discrete()
    np.testing.assert_allclose(system.A[:2, :2], dm.G)
    np.testing.assert_allclose(system.A[:2, 2:3], dm.H)   # the oldest pending demand acts
    # a demand enters at the end of the line and reaches the axis d periods later
    x = np.zeros(system.nstates)
    x = system.A @ x + system.B[:, 0] * 1.0
    assert x[-1] == 1.0 and x[0] == x[1] == 0.0
    for _ in range(model.d - 1):
        x = system.A @ x
    assert x[2] == 1.0
    # a delay-free model is the ZOH model itself
    free = model.to_control(discrete=True, delay=None)
    np.testing.assert_allclose(free.A, dm.G)
    np.testing.assert_allclose(free.B, dm.H)


@pytest.mark.parametrize("kwargs, match", [
    ({"delay": "smith"}, "delay = 'smith'"),
    ({"discrete": False, "delay": "augmented"}, "needs discrete=True"),
    ({"delay": "pade", "pade_order": 0}, "pade_order"),
])
def test_to_control_bad_arguments_are_named(kwargs, match):
    model = PlantModel(J=0.0133, B=0.05, delay=0.05, dt=1e-3, torque_limit=6.75)
    with pytest.raises(ValueError, match=match):
        model.to_control(**kwargs)
