"""Rerun recordings, read back with rerun's own reader (rerun.chunk.RrdReader)."""

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np
import pytest
import rerun as rr

import controllers
from sidestick_env import RerunRecorder, run_episode
from sidestick_env.experiments.recorder import RECORDED
from sidestick_env.cli import main
from sidestick_env.experiments import recording as R
from sidestick_env.experiments import scene
from sidestick_env.base.units import AXES
from sidestick_env.plant import PlantChanges, build_model


class FakeSMC(controllers.LQR):
    """LQR that also reports sliding-mode telemetry (declared as the adaptive SMC declares
    its own), so its views and entities get exercised."""

    name = "smc_test"
    telemetry_signals = controllers.AdaptiveOptimalSMC.telemetry_signals

    def telemetry(self):
        tel = dict(super().telemetry())
        tel.update(sigma=0.5 * tel["u"], rho=0.25, u_eq=tel["u"], u_switch=0.0,
                   reaching_ok=1.0)
        return tel


def _runs(make_env, scenario="nominal_step", seed=0):
    env = make_env(scenario)
    return {(scenario, "lqr"): run_episode(env, controllers.LQR(), seed=seed),
            (scenario, "smc_test"): run_episode(env, FakeSMC(), seed=seed)}


@pytest.fixture(scope="module")
def two_scenarios():
    """LQR and FakeSMC on nominal_step and disturbed, seed 0 (shared: simulating is the cost)."""
    def make(scenario):
        return gym.make("sidestick_env:Sidestick-v0", scenario=scenario)

    return _runs(make) | _runs(make, "disturbed")


def _ns(time):
    return np.round(time * 1e9).astype(np.int64)


def _assert_holds(data, run, traj, names, telemetry=True):
    """The named signals (and the telemetry) of ``traj`` are in ``data``, exactly: same
    times, same lengths, same values."""
    time, signals, tel = R.run_signals(data, run)
    assert np.array_equal(time, np.round(traj.time * 1e9).astype(np.int64))
    assert sorted(signals) == sorted(names)
    for name in names:
        assert signals[name].shape == traj.signals[name].shape, name
        assert np.array_equal(signals[name], traj.signals[name]), name
    assert sorted(tel) == (sorted(traj.telemetry) if telemetry else [])
    for name, values in tel.items():
        assert np.array_equal(values, traj.telemetry[name], equal_nan=True), name


def test_recording_holds_every_signal_and_the_blueprint(two_scenarios, tmp_path):
    runs = two_scenarios
    path = R.record(tmp_path / "runs.rrd", runs, signals=None)
    data = R.read(path)
    for (scenario, controller), traj in runs.items():
        _assert_holds(data, R.run_path(scenario, controller), traj, traj.signals)

    views = R.read_blueprint(path)
    names = {name for _, name, _ in views}
    for title in ("position and reference (rad)", "torque (N m)", "current i_q (A)",
                  "winding temperature (degC)", "sliding surface σ, adaptive gain ρ",
                  "nominal_step: stick", "disturbed: stick"):
        assert title in names, title
    sliding = sum((c for _, n, c in views if n.startswith("sliding")), [])
    assert "+ /nominal_step/smc_test/sliding_surface" in sliding
    assert not any("/lqr/" in q for q in sliding)   # LQR has no sliding surface
    assert ("3D", "nominal_step: stick", ["+ /nominal_step/lqr/gimbal/**",
                                          "+ /nominal_step/smc_test/gimbal/**"]) in views


def test_a_controller_keeps_its_colour_and_name_in_every_view(two_scenarios, tmp_path):
    data = R.read(R.record(tmp_path / "runs.rrd", two_scenarios))
    rgb = R.controller_color("lqr")
    base = (rgb[0] << 24) | (rgb[1] << 16) | (rgb[2] << 8) | 0xFF
    for scenario in ("nominal_step", "disturbed"):
        run = R.run_path(scenario, "lqr")
        for group in ("position", "torque", "current", "temperature"):
            legend = data[f"{run}/{group}"]
            assert legend["SeriesLines:colors"][0] == base, group   # the group's first signal
            assert all(n.startswith("lqr ") for n in legend["SeriesLines:names"])
        grip = data[f"{run}/gimbal/roll_frame/stick/grip"]
        assert grip["Capsules3D:colors"] == [base] and grip["Points3D:labels"] == ["lqr"]
    assert R.controller_color("lqr") != R.controller_color("aosmc")
    # a name outside the palette keeps its colour from one process to the next (CRC-32, not
    # Python's per-process salted hash)
    code = ("from sidestick_env.experiments.colors import controller_color as c; "
            "print(*c('my_pid'))")
    seen = {subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           env=os.environ | {"PYTHONHASHSEED": seed}).stdout
            for seed in ("1", "2")}
    assert seen == {" ".join(map(str, R.controller_color("my_pid"))) + "\n"}


def test_recording_is_deterministic_for_the_same_seed(make_env, tmp_path):
    a = R.record(tmp_path / "a.rrd", _runs(make_env, "random", seed=3))
    b = R.record(tmp_path / "b.rrd", _runs(make_env, "random", seed=3))
    assert R.read_blueprint(a) == R.read_blueprint(b)   # its ids are random, not its views
    first, second = R.read(a), R.read(b)
    first.pop("/__properties")   # start time of the recording
    second.pop("/__properties")
    assert first.keys() == second.keys()
    for entity, comps in first.items():
        assert comps.keys() == second[entity].keys(), entity
        for key, value in comps.items():
            if isinstance(value, np.ndarray):
                assert np.array_equal(value, second[entity][key], equal_nan=True), (entity, key)
            else:
                assert value == second[entity][key], (entity, key)
    c = R.record(tmp_path / "c.rrd", _runs(make_env, "random", seed=4))
    angle = "/random/lqr/position"
    assert not np.array_equal(first[angle]["Scalars:scalars"],
                              R.read(c)[angle]["Scalars:scalars"])
    # rerun's own command agrees: it loads the files, same seed same data, another not
    cli = shutil.which("rerun", path=str(Path(sys.executable).parent)) or shutil.which("rerun")
    if cli:
        def rrd(*args):
            return subprocess.run([cli, "rrd", *map(str, args)], capture_output=True).returncode

        assert rrd("verify", a, b, c) == 0
        assert rrd("compare", a, b) == 0
        assert rrd("compare", a, c) != 0


def test_the_stick_moves_as_mujoco_poses_it(make_env, tmp_path):
    """Compose the recorded rerun transforms (x, y, z, w) and compare with MuJoCo's own
    kinematics at the recorded angles: the grip and the stick's orientation."""
    traj = run_episode(make_env("two_axis"), controllers.LQR(), seed=0)
    data = R.read(R.record(tmp_path / "two.rrd", {("two_axis", "lqr"): traj}))
    root = "/two_axis/lqr/gimbal"
    q_roll = data[f"{root}/roll_frame"]["Transform3D:quaternion"]
    q_pitch = data[f"{root}/roll_frame/stick"]["Transform3D:quaternion"]
    model = build_model(PlantChanges(), visual=True)
    mj = mujoco.MjData(model)
    grip_site = model.site("grip_mid")
    for k in (0, 150, 400, 999):
        for axis in AXES:
            mj.qpos[model.joint(axis).qposadr[0]] = traj["angle"][k, AXES.index(axis)]
        mujoco.mj_kinematics(model, mj)
        q_stick = scene.quat_mul(q_roll[k], q_pitch[k])
        np.testing.assert_allclose(q_stick, scene.xyzw(mj.xquat[model.body("stick").id]),
                                   atol=1e-6)
        np.testing.assert_allclose(scene.quat_rotate(q_stick, grip_site.pos),
                                   mj.site_xpos[grip_site.id], atol=1e-6)
    assert abs(traj["angle"][999, 1]) > 0.1   # roll really moved
    # MuJoCo's capsule is centred on its pos; rerun's starts at its translation
    grip = data[f"{root}/roll_frame/stick/grip"]
    start = np.array(grip["Capsules3D:translations"][0])
    tip = start + scene.quat_rotate(np.array(grip["Capsules3D:quaternions"][0]),
                                      np.array([0.0, 0.0, grip["Capsules3D:lengths"][0]]))
    ends = sorted([start, tip], key=lambda p: p[2])   # the MJCF's quaternion flips z
    np.testing.assert_allclose(ends, [[0, 0, 0.125], [0, 0, 0.195]], atol=1e-6)


def _unwritable_folder(tmp_path):
    folder = tmp_path / "locked"
    folder.mkdir()
    folder.chmod(0o500)
    for candidate in (folder, "/sys"):
        try:
            with tempfile.NamedTemporaryFile(dir=candidate):
                pass
        except OSError:
            return candidate
    pytest.skip("no folder here refuses a new file (root on a writable /sys)")


def test_bad_paths_fail_clearly_before_any_simulation(make_env, tmp_path, monkeypatch, capsys):
    import sidestick_env
    from sidestick_env.experiments import compare

    def no_simulation(*args, **kwargs):
        raise AssertionError("simulated before checking the path")

    monkeypatch.setattr(sidestick_env, "run_episode", no_simulation)
    monkeypatch.setattr(compare, "run", no_simulation)
    missing = tmp_path / "missing" / "run.rrd"
    unwritable = os.path.join(_unwritable_folder(tmp_path), "run.rrd")
    for args, message in ((["--rrd", str(missing)], "does not exist"),
                          (["--rrd", unwritable], "not writable"),
                          (["--rrd", str(tmp_path)], "is a folder")):
        for command in (["run"], ["compare", "--out", str(tmp_path / "out")]):
            assert main(command + args) == 2
            assert message in capsys.readouterr().err

    with pytest.raises(FileNotFoundError, match="does not exist"):
        R.record(missing, {})
    with pytest.raises(FileNotFoundError, match="does not exist"):
        R.RunRecording(missing)   # made before the runs it will hold
    with pytest.raises(PermissionError, match="not writable"):
        R.record(unwritable, {})
    env = make_env()
    with pytest.raises(FileNotFoundError, match="does not exist"):
        RerunRecorder(env, missing)
    assert env.unwrapped.sim.k == -1   # never reset, never stepped


def test_runs_added_one_by_one_and_twice_refused(two_scenarios, tmp_path):
    with R.RunRecording(tmp_path / "added.rrd") as rrd:
        for (scenario, controller), traj in two_scenarios.items():
            rrd.add(scenario, controller, traj)
        with pytest.raises(ValueError, match="already in"):
            rrd.add("disturbed", "lqr", traj)
    with pytest.raises(ValueError, match="closed"):
        rrd.add("disturbed", "other", traj)
    data = R.read(rrd.path)
    for (scenario, controller), traj in two_scenarios.items():
        _assert_holds(data, R.run_path(scenario, controller), traj, R.DEFAULT_SIGNALS)


def test_run_writes_a_recording(tmp_path, capsys):
    out = tmp_path / "run.rrd"
    assert main(["run", "--predictor", "smith", "--rrd", str(out)]) == 0
    assert f"wrote {out}" in capsys.readouterr().out
    data = R.read(out)
    time, signals, telemetry = R.run_signals(data, "/nominal_step/lqr_smith")
    assert signals["angle"].shape == (1000, 1) and "theta_pred" in telemetry
    assert R.read_blueprint(out)


def test_wrapper_file_holds_the_steps_it_saw(make_env, tmp_path):
    path = tmp_path / "agent.rrd"
    env = RerunRecorder(make_env("two_axis"), path, name="lqr", flush_every=128,
                        episode_trigger=lambda i: i != 1)
    first = run_episode(env, controllers.LQR(), seed=0)
    run_episode(env, controllers.LQR(), seed=1)           # not recorded
    third = run_episode(env, controllers.LQR(), seed=2)
    env.reset(seed=3)
    for _ in range(10):                                    # a partial episode
        env.step(np.zeros(2))
    env.close()
    data = R.read(path)
    _assert_holds(data, "/two_axis/lqr/episode_0000", first, RECORDED, False)
    _assert_holds(data, "/two_axis/lqr/episode_0002", third, RECORDED, False)
    assert not any("episode_0001" in e for e in data)
    assert len(data["/two_axis/lqr/episode_0003/position"][R.TIMELINE]) == 10
    assert env.recorded == [f"/two_axis/lqr/episode_{i:04d}" for i in (0, 2, 3)]
    assert ("3D", "two_axis: stick", ["+ /two_axis/lqr/episode_0003/gimbal/**"]) \
        in R.read_blueprint(path)


def test_wrapper_records_to_a_stream_it_is_given(make_env, tmp_path):
    """As to a viewer the user started: the user's stream, left open by the wrapper."""
    rec = rr.RecordingStream("my_training")
    rec.save(tmp_path / "mine.rrd")
    env = RerunRecorder(make_env(), recording=rec, signals=None)
    traj = run_episode(env, controllers.LQR(), seed=0)
    env.close()
    rec.log("/after", rr.TextLog("still open"))
    rec.flush()
    rec.disconnect()
    data = R.read(tmp_path / "mine.rrd")
    _assert_holds(data, "/nominal_step/agent/episode_0000", traj, traj.signals, False)
    assert "/after" in data
