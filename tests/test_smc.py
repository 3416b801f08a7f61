"""The sliding mode controllers: Camacho's tuning rules, the adaptive optimal SMC's surface,
switching term, reaching condition and inertia estimate."""

import numpy as np
import pytest

import controllers
from sidestick_env import run_episode
from sidestick_env.experiments import metrics

from test_lqr import linear_closed_loop, model  # noqa: F401  (fixture)


def test_camacho_tuning_follows_the_published_rules(model):  # noqa: F811
    K, tau, t0 = 1 / model.B, model.J / model.B, model.delay
    lit = controllers.CamachoSMC.tuning(model, "fopdt")
    assert lit["lambda1"] == pytest.approx((t0 + tau) / (t0 * tau))
    assert lit["lambda0"] == pytest.approx(lit["lambda1"] ** 2 / 4)
    assert lit["K_D"] == pytest.approx(0.51 / K * (tau / t0) ** 0.76)
    assert lit["delta"] == pytest.approx(0.68 + 0.12 * K * lit["K_D"] * lit["lambda1"])
    integ = controllers.CamachoSMC.tuning(model, "integrating")
    assert integ["lambda1"] == pytest.approx(1 / tau)
    assert integ["lambda0"] == pytest.approx(1 / (4 * tau ** 2))


def test_sigma_stays_at_numerical_zero_on_the_nominal_model(model):  # noqa: F811
    """Plant = nominal linear model, no saturation: sigma(k) = 0 to rounding, even with the
    switching term armed (rho = 0.5), for the exact and the paper's Smith predictor."""
    for predictor in ("exact", "smith"):
        policy = controllers.AdaptiveOptimalSMC(predictor=predictor, rho_source="fixed", rho=0.5)
        sigmas = []

        class Spy:
            def reset(self, m):
                policy.reset(m)

            def __call__(self, obs):
                u = policy(obs)
                sigmas.append(policy.telemetry()["sigma"])
                return u

        linear_closed_loop(model, Spy(), 0.261, 800)
        assert max(abs(s) for s in sigmas) < 1e-9, predictor


def test_on_its_surface_the_proposed_law_is_the_lqr_law(model):  # noqa: F811
    a = linear_closed_loop(model, controllers.AdaptiveOptimalSMC(predictor="exact"), 0.261, 800)
    b = linear_closed_loop(model, controllers.LQR(predictor="exact"), 0.261, 800)
    np.testing.assert_allclose(a, b, atol=1e-9)


def test_reaching_condition_holds_with_default_delta_and_breaks_with_a_small_one(make_env):
    env = make_env("disturbed")
    default = controllers.AdaptiveOptimalSMC(rho_source="fixed", rho=0.5)
    small = controllers.AdaptiveOptimalSMC(rho_source="fixed", rho=0.5, delta=0.01)
    a = run_episode(env, default, seed=0)
    b = run_episode(env, small, seed=0)
    assert np.all(a["reaching_ok"] == 1.0) and default.reaching_violations == 0
    assert small.reaching_violations > 100 and np.mean(b["reaching_ok"]) < 0.9
    # the violated condition shows as chattering: far more input variation
    assert metrics.compute(b)["total_variation"] > 5 * metrics.compute(a)["total_variation"]


@pytest.mark.parametrize("scenario, true_rho", [("nominal_step", 0.0), ("disturbed", 0.25),
                                                ("pilot_inertia", 1.0)])
def test_online_inertia_estimate_finds_rho(make_env, scenario, true_rho):
    env = make_env(scenario)
    traj = run_episode(env, controllers.make("aosmc"), seed=0)
    truth = env.unwrapped.true_model()
    nominal = env.unwrapped.nominal_model()
    exact = min(1.0, abs(truth.J - nominal.J) / nominal.J)
    assert exact == pytest.approx(true_rho, abs=0.03)
    assert traj["rho"][350] == pytest.approx(exact, abs=0.05)  # before any load step


def test_oracle_rho_is_the_true_inertia_ratio(make_env):
    traj = run_episode(make_env("disturbed"), controllers.make("aosmc_oracle"), seed=0)
    assert np.allclose(traj["rho"], 0.25, atol=1e-9)


def test_telemetry_names_and_bad_options():
    policy = controllers.make("aosmc")
    from sidestick_env.env import SidestickEnv

    env = SidestickEnv()
    run_episode(env, policy, seed=0)
    assert {"sigma", "rho", "theta_pred", "omega_pred", "u_eq", "u_switch",
            "reaching_ok"} <= set(policy.telemetry())
    with pytest.raises(ValueError, match="rho_source = 'guess'"):
        controllers.AdaptiveOptimalSMC(rho_source="guess")
    with pytest.raises(ValueError, match="delta = 0"):
        controllers.AdaptiveOptimalSMC(delta=0)
    with pytest.raises(ValueError, match="variant = 'pid'"):
        controllers.CamachoSMC(variant="pid")
