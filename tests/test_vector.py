"""The native vector env and its batched simulation: each sub-env is the single env."""

import gymnasium as gym
import numpy as np
import pytest

import sidestick_env.batch
import sidestick_env.sim
from sidestick_env import SCENARIOS, SidestickEnv, SidestickVectorEnv
from sidestick_env.base.signals import SIMULATED

N = 3


def _law(obs: np.ndarray) -> np.ndarray:
    """A PD law on every axis of an observation batch (N, 4 n_axes) -> (N, n_axes): a closed
    loop, so a difference would grow."""
    axes = obs.shape[1] // 4
    return np.stack([3.0 * (obs[:, 4 * i + 2] - obs[:, 4 * i]) - 0.2 * obs[:, 4 * i + 1]
                     for i in range(axes)], axis=1)


def _compare(name: str, steps: int, seed: int = 5) -> None:
    vec = gym.make_vec("sidestick_env:Sidestick-v0", num_envs=N,
                       vectorization_mode="vector_entry_point", scenario=name)
    singles = [SidestickEnv(name) for _ in range(N)]
    obs, info = vec.reset(seed=seed)
    sobs = [env.reset(seed=seed + i)[0] for i, env in enumerate(singles)]
    names = [s.name for s in SIMULATED if s.name != "termination"]
    got, want = [], []   # per step: observations, rewards, ends and every signal, flat
    ended = [False] * N
    for k in range(steps):
        act = _law(obs)
        row = [obs.ravel()]
        obs, reward, term, trunc, info = vec.step(act)
        expect = [np.concatenate(sobs)]
        for i, env in enumerate(singles):
            if ended[i]:   # NEXT_STEP autoreset: the single env is reset without a seed
                sobs[i], sinfo = env.reset()
                r, t, tr, ended[i] = 0.0, False, False, False
            else:
                sobs[i], r, t, tr, sinfo = env.step(_law(sobs[i][None])[0])
                ended[i] = t or tr
            expect.append([r, t, tr, sinfo["termination"] == ""])
            row.append([reward[i], term[i], trunc[i], info["termination"][i] == ""])
            expect += [np.ravel(np.asarray(sinfo[n], float)) for n in names]
            row += [np.ravel(np.asarray(info[n][i], float)) for n in names]
        got.append(np.concatenate([np.ravel(np.asarray(x, float)) for x in row]))
        want.append(np.concatenate([np.ravel(np.asarray(x, float)) for x in expect]))
    assert np.ptp(np.array(want)[:, :obs.size]) > 0   # the sticks moved
    np.testing.assert_allclose(np.array(got), np.array(want), rtol=0, atol=1e-9, err_msg=name)
    vec.close()


@pytest.mark.parametrize("name", list(SCENARIOS))
def test_each_sub_env_follows_the_single_env_with_its_seed(name, monkeypatch):
    """Every registered scenario (the haptic ones too), long enough to see the pilot grab and
    release and the schedule cross a chunk; a 0.3 s episode so the autoreset is crossed."""
    for module in (sidestick_env.sim, sidestick_env.batch):
        monkeypatch.setattr(module, "CHUNK", 97)   # chunks cross within the steps below
    scenario = SCENARIOS[name]
    pilot = scenario.pilot
    events = [0.0] if pilot is None else [t for t in pilot.hold if np.isfinite(t)] + [
        p.points[0][0] + 0.1 for p in pilot.force.values()]   # grab, release, first push
    last = max(events)
    duration = min(scenario.duration, max(0.3, last + 0.05))
    import dataclasses
    short = dataclasses.replace(scenario, duration=round(duration, 3))
    monkeypatch.setitem(SCENARIOS, name, short)
    _compare(name, int(round(short.duration * 1e3)) + 40)


def test_random_sub_envs_draw_their_own_plants():
    vec = SidestickVectorEnv(4, "random", nthread=0)
    vec.reset(seed=1)
    plants = {sim.realized.plant for sim in vec.batch.sims}
    assert len(plants) == 4
    vec.close()


@pytest.mark.parametrize("actions, message", [
    (np.zeros((2, 2)), "shape"), (np.full((3, 1), np.nan), "finite"), ("x", "numeric")])
def test_bad_actions_raise_naming_the_problem(actions, message):
    vec = SidestickVectorEnv(3, "nominal_step", nthread=0)
    vec.reset(seed=0)
    with pytest.raises(ValueError, match=message):
        vec.step(actions)
    vec.close()


def test_info_holds_arrays_over_the_sub_envs():
    vec = SidestickVectorEnv(2, "two_axis", nthread=0)
    obs, info = vec.reset(seed=0)
    obs, reward, term, trunc, info = vec.step(np.zeros((2, 2)))
    assert obs.shape == (2, 8) and reward.shape == (2,) and term.dtype == bool
    assert info["actuator_torque"].shape == (2, 4) and info["angle"].shape == (2, 2)
    assert vec.metadata["autoreset_mode"] == gym.vector.AutoresetMode.NEXT_STEP
    vec.close()


def test_a_diverging_sub_env_terminates_as_the_single_env_then_starts_again():
    """The actuator model of a 100 N m/A map blows up under a bang-bang demand (as in
    test_robustness): the sub-env ends at the same period, with the same reason, its state
    NaN; the next step resets it."""
    from sidestick_env.magnetics import TorqueMap

    absurd = TorqueMap.linear(100.0, 5.0)
    vec = SidestickVectorEnv(2, "nominal_step", torque_map=absurd, nthread=0)
    single = SidestickEnv("nominal_step", torque_map=absurd)
    vec.reset(seed=0)
    single.reset(seed=0)
    for k in range(200):
        u = 1000.0 if (k // 3) % 2 else -1000.0
        obs, reward, term, trunc, info = vec.step(np.full((2, 1), u))
        sobs, sreward, sterm, strunc, sinfo = single.step(np.array([u]))
        np.testing.assert_allclose(obs[0], sobs, atol=1e-9)   # NaN where it is NaN
        assert (term[0], trunc[0]) == (sterm, strunc)
        if sterm:
            break
    assert sterm and term.all() and np.isnan(obs[:, :2]).all() and np.isnan(reward).all()
    assert info["termination"][0] == sinfo["termination"]
    assert sinfo["termination"].startswith("actuator_instability")
    obs, reward, term, trunc, info = vec.step(np.zeros((2, 1)))   # NEXT_STEP: started again
    assert np.isfinite(obs).all() and not term.any() and info["termination"] == ["", ""]
    vec.close()
