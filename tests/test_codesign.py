"""Co-design: the front is non-dominated, the controller is designed per plant."""

import pytest

from sidestick_env.experiments import codesign


def point(level, mass, error, met=True, recovered=True):
    return {"level": level, "mass": mass, "requirement_met": met,
            "closed_loop": {"rms_delayed": error, "recovered": recovered}}


def test_the_front_keeps_exactly_the_non_dominated_feasible_points():
    pts = [point(1, 0.3, 30.0), point(2, 0.4, 25.0), point(3, 0.45, 26.0),   # 3: dominated
           point(4, 0.5, 20.0), point(5, 0.2, 10.0, met=False),             # 5: infeasible
           point(6, 0.25, 5.0, recovered=False), point(7, 0.3, 30.0)]       # 7: a tie with 1
    front = codesign.pareto(pts)
    assert [p["level"] for p in front] == [1, 7, 2, 4]
    for p in front:
        assert not any(q["mass"] <= p["mass"] and q["closed_loop"]["rms_delayed"]
                       <= p["closed_loop"]["rms_delayed"] and q is not p and
                       (q["mass"], q["closed_loop"]["rms_delayed"]) != (p["mass"], p["closed_loop"]
                                                                       ["rms_delayed"])
                       for q in front)


def test_the_controller_is_designed_to_use_the_plant_s_torque():
    import gymnasium as gym

    from controllers.lqr import dlqr

    env = gym.make("sidestick_env:Sidestick-v0", scenario=codesign.disturbed())
    model = env.unwrapped.nominal_model()
    options = codesign.designed("aosmc", model)
    k1 = float(dlqr(model, options["q"], 1.0)[0, 0])
    assert k1 * codesign.STEP == pytest.approx(codesign.AUTHORITY * model.torque_limit,
                                               rel=1e-6)
    assert codesign.designed("camacho", model) == {}   # not LQR-based: as registered
    assert codesign.disturbed().duration >= 2.5          # the recovery is in the run
