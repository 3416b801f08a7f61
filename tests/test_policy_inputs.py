"""Controllers and bad input: a bad observation is refused by name and poisons nothing, a call
before reset says so, and the Smith variant's sliding surface does not wind up."""

import dataclasses
import math

import numpy as np
import pytest

import controllers
from controllers.aosmc import SIGMA_MAX
from sidestick_env import SCENARIOS, SidestickEnv, run_episode

MODEL = SidestickEnv().nominal_model()
# the laws that read the observation ("none" sends 0 N m whatever it is given)
LAWS = sorted(n for n, (cls, _, _) in controllers.REGISTRY.items()
              if cls is not controllers.NoTorque)


def observations(n=120):
    """A stick moving toward a 0.2 rad reference."""
    t = np.arange(n) * 1e-3
    return [np.array([0.2 * (1 - math.exp(-x / 0.05)), 4 * math.exp(-x / 0.05), 0.2, 0.0])
            for x in t]


@pytest.mark.parametrize("name", LAWS)
def test_a_bad_observation_is_refused_and_poisons_nothing(name):
    clean, hit = controllers.make(name), controllers.make(name)
    clean.reset(MODEL)
    hit.reset(MODEL)
    for k, obs in enumerate(observations()):
        if k == 40:
            for bad, message in ((np.array([np.nan, 0, 0.2, 0]), "not finite"),
                                 (np.array([0, np.inf, 0.2, 0]), "not finite"),
                                 (np.array([0.0, 0.0, 0.2]), "must be 4 numbers"),
                                 (["a", "b", "c", "d"], "must be 4 numbers")):
                with pytest.raises(ValueError, match=message):
                    hit(bad)
        assert clean(obs).tolist() == hit(obs).tolist(), k   # the same state after it


@pytest.mark.parametrize("name", LAWS)
def test_a_call_before_reset_says_so(name):
    policy = controllers.make(name)
    with pytest.raises(RuntimeError, match=r"call reset\(model\) before"):
        policy(observations(1)[0])
    assert policy.telemetry() == {}


@pytest.mark.parametrize("name", ["lqr", "camacho", "aosmc"])
def test_a_reset_with_something_else_than_a_model_is_named(name):
    with pytest.raises(TypeError, match="expected a PlantModel"):
        controllers.make(name).reset("pitch")


def test_the_smith_variants_sliding_surface_does_not_wind_up_under_a_constant_load():
    """Under a constant load the Smith predictor's rate estimate carries w/B, so the surface's
    sum grows every step (about 19 N m per second); with rho = 0 (J = J_nom) it does not act,
    but it must not run away (1e3 N m after 60 s): it stops at SIGMA_MAX x the torque limit
    (passing it by at most the one step that crossed it)."""
    scenario = dataclasses.replace(SCENARIOS["constant_load"], duration=12.0)
    traj = run_episode(SidestickEnv(scenario), controllers.make("aosmc_smith"), seed=0)
    sigma = np.abs(traj["sigma"])
    bound = SIGMA_MAX * MODEL.torque_limit
    assert sigma.max() <= bound + np.max(np.abs(np.diff(traj["sigma"])))
    assert sigma[-1] > 0.9 * bound   # it did press against the bound: the wind-up was real
