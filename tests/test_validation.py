"""Every input either works or raises a named error: the env's arguments, reset and actions,
scenarios, designs, torque maps and the file loaders, by hand and by property (hypothesis,
bounded and derandomized so the suite stays fast and repeatable)."""

import dataclasses
import json
import math
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from sidestick_env import SCENARIOS, SidestickEnv, Trajectory
from sidestick_env.base import assets
from sidestick_env.base.params import Drive, Timing
from sidestick_env.magnetics import TorqueMap
from sidestick_env.magnetics.design import ActuatorDesign, Materials
from sidestick_env.plant import PlantChanges
from sidestick_env.scenarios import LoadStep, Noise, RandomRanges, Scenario, Sine, Step

# SIDESTICK_EXAMPLES=2000 pytest tests/test_validation.py: a deeper search than the suite's
FAST = settings(max_examples=int(os.environ.get("SIDESTICK_EXAMPLES", 40)), derandomize=True, deadline=None, database=None,
                suppress_health_check=[HealthCheck.too_slow])
NAMED = (ValueError, TypeError)

# anything a user might pass where a number, flag or name is expected
odd = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6), st.text(max_size=5),
    st.floats(allow_nan=True, allow_infinity=True),
    st.floats(-1.0, 1.0).map(np.float32), st.floats(0.0, 1.0).map(np.float64),
    st.integers(0, 100).map(np.int64), st.lists(st.floats(0, 1), max_size=2),
    st.just({"a": 1}))


def names_it(exc, name):
    assert name in str(exc), f"{type(exc).__name__}: {exc} does not name {name!r}"


# --- the env's arguments, reset and actions ------------------------------------------------
@pytest.mark.parametrize("kwargs, error, message", [
    ({"delay": True}, TypeError, "delay = True is not a number"),
    ({"control_period": "1e-3"}, TypeError, "control_period = '1e-3' is not a number"),
    ({"ideal_current_loop": "no"}, TypeError, "ideal_current_loop = 'no' must be True or False"),
    ({"drive": {"bus_voltage": 28}}, TypeError, "drive = .*expected Drive or None"),
    ({"torque_map": 3}, TypeError, "torque_map = 3: expected"),
    ({"mjcf": 1}, TypeError, "mjcf = 1: expected"),
    ({"width": 0}, ValueError, "width = 0: expected a whole number of pixels"),
    ({"height": 2.5}, ValueError, "height = 2.5"),
    ({"scenario": ["nominal_step"]}, ValueError, "unknown scenario"),
])
def test_wrong_types_of_arguments_are_named(kwargs, error, message):
    with pytest.raises(error, match=message):
        SidestickEnv(**kwargs)


def test_a_numpy_float32_period_is_read_as_the_decimal_it_prints_as():
    env = SidestickEnv(control_period=np.float32(1e-3), delay=np.float32(0.05))
    assert env.timing.control_period == 1e-3 and env.timing.delay == 0.05
    assert type(env.timing.delay) is float


@pytest.mark.parametrize("seed, error", [(-1, ValueError), (1.5, ValueError),
                                         ("0", ValueError), (True, ValueError)])
def test_bad_seeds_are_named(seed, error):
    env = SidestickEnv()
    with pytest.raises(error, match="seed = "):
        env.reset(seed=seed)
    env.reset(seed=np.int64(3))   # a numpy integer is a seed


def test_reset_options_are_refused_not_ignored():
    env = SidestickEnv()
    env.reset(seed=0, options={})   # no option given: fine
    with pytest.raises(ValueError, match=r"reset options \['initial_angle'\] are not "
                                         r"supported; allowed: angle, rate, scenario"):
        env.reset(options={"initial_angle": 0.1})
    with pytest.raises(TypeError, match="options"):
        env.reset(options=["initial_angle"])


def mostly(good, bad=odd):
    """Three times in four a good value, else anything: most examples then mix good
    arguments with one or two bad ones, and some are all good."""
    return st.integers(0, 3).flatmap(lambda i: bad if i == 0 else good)


@FAST
@given(control_period=mostly(st.sampled_from([1e-3, 5e-4, np.float32(1e-3)])),
       delay=mostly(st.sampled_from([0.05, 0.0, 0.02])),
       ideal=mostly(st.sampled_from([False, True, np.bool_(True)])),
       width=mostly(st.sampled_from([480, 64, np.int64(32)])))
def test_any_env_arguments_work_or_raise_a_named_error(control_period, delay, ideal, width):
    kwargs = {"control_period": control_period, "delay": delay, "ideal_current_loop": ideal,
              "width": width}
    try:
        env = SidestickEnv(**kwargs)
    except NAMED as exc:
        assert any(name in str(exc) for name in
                   ("control_period", "delay", "ideal_current_loop", "width", "physics_dt")), exc
        return
    obs, _ = env.reset(seed=0)
    assert np.all(np.isfinite(obs))
    event("env made")


@FAST
@given(seed=odd, options=st.one_of(st.none(), st.dictionaries(st.text(max_size=3), odd,
                                                              max_size=2)))
def test_any_reset_works_or_raises_a_named_error(seed, options):
    env = SidestickEnv()
    try:
        obs, info = env.reset(seed=seed, options=options)
    except NAMED as exc:
        assert "seed" in str(exc) or "options" in str(exc), exc
        return
    assert obs.shape == (4,) and info["time"] == 0.0
    event("reset")


@FAST
@given(action=mostly(st.floats(-10, 10).map(lambda x: np.array([x])), st.one_of(
    odd, st.lists(st.floats(allow_nan=True, allow_infinity=True), max_size=3).map(np.array),
    st.floats(-100, 100).map(lambda x: np.array([x], dtype=np.float32)))))
def test_any_action_works_or_raises_a_named_error(action):
    env = SidestickEnv()
    env.reset(seed=0)
    try:
        obs, reward, terminated, truncated, info = env.step(action)
    except ValueError as exc:
        assert "action" in str(exc), exc
        return
    assert np.all(np.isfinite(obs)) and not terminated
    assert abs(info["applied"][0]) <= env.torque_limit
    event("stepped")


# --- scenarios -----------------------------------------------------------------------------
@pytest.mark.parametrize("build, message", [
    (lambda: Step(math.nan), "step.amplitude = nan"),
    (lambda: Step(0.1, time=math.inf), "step.time = inf"),
    (lambda: Sine(0.1, -1.0), "sine.frequency = -1.0"),
    (lambda: LoadStep(1e9, 0.4), "load.magnitude = 1000000000.0 N m is out of range"),
    (lambda: LoadStep(0.5, "0.4"), "load.time = '0.4' is not a number"),
    (lambda: RandomRanges(load=(1.0, -1.0)), "randomize.load.*low must be <= high"),
    (lambda: RandomRanges(inertia_scale=(0.5, 100.0)), "inertia_scale = 100.0"),
    (lambda: Scenario("", "", 1.0, {"pitch": Step(0.1)}), "name must not be empty"),
    (lambda: Scenario("x", "", 1.0, {"pitch": 0.1}), r"references\['pitch'\] = 0.1 must be"),
    (lambda: Scenario("x", "", 1.0, {"pitch": Step(0.1)}, {"pitch": 0.5}), "loads"),
    (lambda: Scenario("x", "", 1.0, {"pitch": Step(0.1)}, noise=0.1), "noise"),
    (lambda: Scenario("x", "", 1e9, {"pitch": Step(0.1)}), "duration = 1000000000.0"),
])
def test_scenario_fields_are_validated(build, message):
    with pytest.raises(NAMED, match=message):
        build()


number = st.one_of(st.floats(allow_nan=True, allow_infinity=True), st.integers(-10, 10),
                   st.floats(-1, 1), st.just("1"), st.none(), st.booleans())


@FAST
@given(kind=st.sampled_from(["step", "sine"]), a=mostly(st.floats(-0.26, 0.26), number),
       b=mostly(st.floats(0.0, 5.0), number), load=mostly(st.floats(-50, 50), number),
       t=mostly(st.floats(0, 10), number), duration=mostly(st.floats(0.001, 3600), number),
       axis=mostly(st.sampled_from(["pitch", "roll"]), st.sampled_from(["yaw", 3, None])))
def test_any_scenario_works_or_raises_a_named_error(kind, a, b, load, t, duration, axis):
    try:
        ref = Step(a, time=b) if kind == "step" else Sine(a, b)
        scenario = Scenario("mine", "", duration, {axis: ref}, {axis: LoadStep(load, t)})
    except NAMED as exc:
        assert any(n in str(exc) for n in ("amplitude", "time", "frequency", "magnitude",
                                           "duration", "axis", "peak")), exc
        return
    event("scenario made")
    assert Scenario.from_dict(scenario.to_dict()) == scenario
    values = scenario.sample(np.linspace(0.0, scenario.duration, 7))
    assert all(np.all(np.isfinite(v)) for v in values.values())


json_values = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(-5, 5), st.floats(allow_nan=True),
              st.text(max_size=4)),
    lambda inner: st.one_of(st.lists(inner, max_size=3),
                            st.dictionaries(st.text(max_size=6), inner, max_size=3)),
    max_leaves=12)


def mutations(base: dict):
    """``base`` with one field (at any depth) replaced by any JSON value, or removed."""
    def paths(d, prefix=()):
        for k, v in d.items():
            yield prefix + (k,)
            if isinstance(v, dict):
                yield from paths(v, prefix + (k,))

    keys = list(paths(base))

    @st.composite
    def mutate(draw):
        data = json.loads(json.dumps(base))
        path = draw(st.sampled_from(keys))
        node = data
        for k in path[:-1]:
            node = node[k]
        if draw(st.booleans()):
            node[path[-1]] = draw(json_values)
        else:
            del node[path[-1]]
        return data

    return mutate()


@FAST
@given(data=st.one_of(json_values, mutations(SCENARIOS["disturbed"].to_dict()),
                      mutations(SCENARIOS["random"].to_dict())))
def test_any_scenario_dict_gives_a_scenario_or_a_value_error(data):
    try:
        Scenario.from_dict(data)
    except ValueError as exc:
        assert str(exc).startswith("scenario"), exc
        return
    event("scenario read")


# --- designs and torque maps ---------------------------------------------------------------
def test_the_papers_116_t_misprint_is_refused_by_name(tmp_path):
    with pytest.raises(ValueError, match=r"materials\.remanence = 116 T is out of range: "
                                         r"allowed 0\.1 to 1\.6 T"):
        ActuatorDesign(materials=Materials(remanence=116))
    data = json.loads(assets.REFERENCE_DESIGN.read_text())
    data["materials"]["winding_max_temperature"] = -5
    data["max_fill_factor"] = 3.0
    path = tmp_path / "design.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError) as err:
        ActuatorDesign.load(path)
    for needle in (str(path), "winding_max_temperature = -5 degC", "max_fill_factor = 3.0"):
        assert needle in str(err.value)


@FAST
@given(data=mutations(json.loads(assets.REFERENCE_DESIGN.read_text())))
def test_any_design_dict_gives_a_design_or_a_named_error(data):
    try:
        design = ActuatorDesign.from_dict(data)
    except NAMED as exc:
        assert "design" in str(exc) or "=" in str(exc), exc
        return
    assert design.violations() == [] and design.mass > 0
    event("design read")


def flat_map(**changes):
    fields = dict(theta=np.linspace(-20, 20, 41) * math.pi / 180, i_q=np.linspace(-4, 4, 9),
                  rated_current=2.9)
    fields |= changes
    torque = np.outer(np.ones(len(fields["theta"])), 1.1 * np.asarray(fields["i_q"]))
    return TorqueMap(torque=fields.pop("torque", torque), **fields)


@pytest.mark.parametrize("changes, message", [
    ({"theta": np.linspace(-20, 20, 41)}, "look like degrees"),
    ({"theta": np.linspace(-2, 2, 41) * math.pi / 180}, r"must cover \+-20 deg"),
    ({"i_q": np.linspace(-1, 1, 9)}, r"must cover \+- rated_current = 2.9 A"),
    ({"torque": -np.ones((41, 9))}, "rated torque"),
    ({"rated_current": "2.9"}, "rated_current = '2.9'"),
])
def test_torque_maps_that_would_be_extrapolated_or_misread_are_refused(changes, message):
    assert flat_map().rated_torque == pytest.approx(1.1 * 2.9)
    with pytest.raises(ValueError, match=message):
        flat_map(**changes)


def test_a_torque_map_file_with_an_invalid_design_names_the_file(tmp_path):
    data = json.loads(assets.TORQUE_MAP.read_text())
    data["design"]["materials"]["remanence"] = 116
    path = tmp_path / "map.json"
    path.write_text(json.dumps(data))
    with pytest.raises(ValueError, match=f"(?s)torque map file {path}: .*remanence = 116 T"):
        TorqueMap.load(path)


small_map = {"format": "sidestick-torque-map/1", "theta": [-0.35, 0.0, 0.35],
             "i_q": [-3.0, 0.0, 3.0], "torque": [[-3.0, 0.0, 3.0]] * 3, "rated_current": 2.0}


@FAST
@given(data=st.one_of(json_values, st.just(small_map), mutations(small_map)))
def test_any_torque_map_file_gives_a_map_or_a_value_error(tmp_path_factory, data):
    path = tmp_path_factory.mktemp("maps") / "map.json"
    path.write_text(json.dumps(data))
    try:
        tmap = TorqueMap.load(path)
    except ValueError as exc:
        assert str(path) in str(exc), exc
        return
    assert tmap.rated_torque > 0
    event("map read")


def short_trajectory() -> dict:
    import controllers
    from sidestick_env import run_episode

    mine = Scenario("short", "", 0.01, {"pitch": Step(0.1)}, {"pitch": LoadStep(0.1, 0.005)})
    return run_episode(SidestickEnv(mine), controllers.LQR(), seed=0).to_dict()


SHORT = short_trajectory()


@FAST
@given(content=st.one_of(
    st.binary(max_size=40), json_values.map(lambda v: json.dumps(v).encode()),
    st.just(json.dumps(SHORT).encode()), mutations(SHORT).map(lambda d: json.dumps(d).encode())))
def test_any_trajectory_file_gives_a_trajectory_or_a_value_error(tmp_path_factory, content):
    path = tmp_path_factory.mktemp("traj") / "t.json"
    path.write_bytes(content)
    try:
        traj = Trajectory.load(path)
    except ValueError as exc:
        assert f"trajectory file {path}" in str(exc), exc
        return
    event("trajectory read")
    assert all(len(v) == len(traj) for v in traj.signals.values())


def test_drive_and_plant_figures_are_validated():
    with pytest.raises(TypeError, match="bus_voltage = '28' is not a number"):
        Drive(bus_voltage="28")
    with pytest.raises(ValueError, match="derating_start = 150 degC must be below"):
        Drive(derating_start=150.0)
    with pytest.raises(TypeError, match="damping = True"):
        PlantChanges(damping=True)
    with pytest.raises(ValueError, match="noise.rate = nan"):
        Noise(rate=math.nan)
    assert dataclasses.replace(Timing(), delay=0.0).delay_steps == 0
