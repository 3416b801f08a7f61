"""The gymnasium environment: API, determinism, scenarios and bad input."""

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import controllers
from sidestick_env import SCENARIOS, SidestickEnv, Trajectory, run_episode
from sidestick_env.experiments import metrics


def test_check_env_passes():
    check_env(SidestickEnv("random"), skip_render_check=True)
    check_env(SidestickEnv("two_axis"), skip_render_check=True)


def test_make_by_id_with_a_scenario(make_env):
    env = make_env("disturbed")
    assert env.unwrapped.scenario.name == "disturbed"
    obs, info = env.reset(seed=3)
    assert obs.shape == (4,) and env.action_space.shape == (1,)
    assert obs[2] == pytest.approx(0.261)


def test_same_seed_gives_bit_identical_trajectories(make_env):
    a = run_episode(make_env("random"), controllers.LQR(), seed=11)
    b = run_episode(make_env("random"), controllers.LQR(), seed=11)
    c = run_episode(make_env("random"), controllers.LQR(), seed=12)
    for name in a.signals:
        assert np.array_equal(a[name], b[name]), name
    assert a.meta["scenario_figures"] == b.meta["scenario_figures"]
    assert a.meta["scenario_figures"]["plant"] != c.meta["scenario_figures"]["plant"]
    assert not np.array_equal(a["measured_angle"], a["angle"])  # the noise is there


@pytest.mark.parametrize("name", sorted(SCENARIOS))
def test_every_scenario_runs_under_lqr(make_env, name):
    traj = run_episode(make_env(name), controllers.LQR(), seed=0)
    n = round(SCENARIOS[name].duration / 1e-3)
    assert len(traj) == n
    assert np.all(np.isfinite(traj["angle"]))
    for axis in traj.meta["axes"]:
        metrics.compute(traj, axis)


def test_two_axis_controls_both_axes(make_env):
    traj = run_episode(make_env("two_axis"), controllers.LQR(), seed=0)
    final = traj["angle"][-1]
    np.testing.assert_allclose(final, [0.261, np.deg2rad(-10)], atol=0.005)
    assert "pitch.theta_pred" in traj.telemetry and "roll.theta_pred" in traj.telemetry


def test_trajectory_json_roundtrip(make_env, tmp_path):
    traj = run_episode(make_env("nominal_step"), controllers.LQR(), seed=0)
    back = Trajectory.load(traj.save(tmp_path / "t.json"))
    np.testing.assert_array_equal(back["angle"], traj["angle"])
    np.testing.assert_array_equal(back["theta_pred"], traj["theta_pred"])
    assert back.meta["scenario"] == "nominal_step"


@pytest.mark.parametrize("action, message", [
    (np.array([np.nan]), "must be finite"),
    (np.array([np.inf]), "must be finite"),
    (np.array([1.0, 2.0]), r"shape \(2,\), expected \(1,\)"),
    (np.zeros((1, 1)), "shape"),
    ("torque", "not numeric"),
])
def test_bad_actions_raise_naming_the_problem(action, message):
    env = SidestickEnv()
    env.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        env.step(action)


def test_torque_beyond_the_limit_is_saturated_and_counted():
    env = SidestickEnv("nominal_step", delay=0.0)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.array([0.5]))
    assert not info["saturated"] and info["saturation_count"] == 0
    _, _, _, _, info = env.step(np.array([100.0]))
    assert info["saturated"] and info["saturation_count"] == 1
    assert info["demand"][0] == pytest.approx(env.torque_limit)


@pytest.mark.parametrize("kwargs, message", [
    ({"scenario": "nope"}, "unknown scenario 'nope'"),
    ({"delay": -0.01}, "delay = -0.01 s is out of range"),
    ({"control_period": 0.0}, "control_period = 0.0 s is out of range"),
    ({"delay": 0.0505}, "not a whole number"),
    ({"render_mode": "human"}, "render_mode"),
])
def test_bad_parameters_raise_naming_the_parameter(kwargs, message):
    with pytest.raises(ValueError, match=message):
        SidestickEnv(**kwargs)


def test_scenario_parameters_are_validated():
    from sidestick_env.plant import PlantChanges
    from sidestick_env.scenarios import Scenario, Step

    with pytest.raises(ValueError, match="hand_mass = -1"):
        PlantChanges(hand_mass=-1)
    with pytest.raises(ValueError, match="exceeds the"):
        Scenario("big", "", 1.0, {"pitch": Step(0.5)})
    with pytest.raises(ValueError, match="unknown axis 'yaw'"):
        Scenario("yaw", "", 1.0, {"yaw": Step(0.1)})


def test_step_before_reset_and_after_the_end_raise():
    env = SidestickEnv("nominal_step")
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(1))
    env.reset(seed=0)
    for _ in range(1000):
        *_, truncated, _ = env.step(np.zeros(1))
    assert truncated
    with pytest.raises(RuntimeError, match="episode ended"):
        env.step(np.zeros(1))


def test_render_rgb_array_headless(make_env):
    env = make_env("pilot_inertia", render_mode="rgb_array", width=96, height=64)
    env.reset(seed=0)
    frame = env.render()
    assert frame.shape == (64, 96, 3) and frame.dtype == np.uint8
    assert frame.mean() > 5  # something was drawn
    env.close()
