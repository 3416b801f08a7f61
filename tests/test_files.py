"""Files: atomic writes (a failed or interrupted write leaves the previous file), batches of
outputs that replace their targets together, loaders that name the file, and recordings that
cannot be corrupted by a second writer."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

from sidestick_env.base import files


def leftovers(folder):
    return sorted(p.name for p in folder.iterdir() if p.name.startswith("."))


def test_a_failed_write_leaves_the_previous_file_and_no_temporary(tmp_path):
    target = tmp_path / "metrics.json"
    files.write(target, {"good": 1})
    with pytest.raises(TypeError):
        files.write(target, {"bad": object.__new__(type)})   # json cannot encode it
    with pytest.raises(KeyboardInterrupt):
        with files.atomic(target) as tmp:
            tmp.write_text('{"trunc')
            raise KeyboardInterrupt
    assert json.loads(target.read_text()) == {"good": 1}
    assert leftovers(tmp_path) == []


def test_an_atomic_file_gets_the_permissions_of_a_new_file(tmp_path):
    plain = tmp_path / "plain.txt"
    plain.write_text("x")
    written = files.write_text(tmp_path / "atomic.txt", "x")
    assert os.stat(written).st_mode == os.stat(plain).st_mode


def test_a_batch_replaces_all_its_outputs_at_its_end_or_none(tmp_path):
    a, b = tmp_path / "a.json", tmp_path / "b.png"
    files.write(a, "old a")
    files.write_text(b, "old b")
    with pytest.raises(RuntimeError):
        with files.batch():
            files.write(a, "new a")
            assert json.loads(a.read_text()) == "old a"   # not yet
            raise RuntimeError("interrupted between the two outputs")
    assert json.loads(a.read_text()) == "old a" and b.read_text() == "old b"
    assert leftovers(tmp_path) == []
    with files.batch():
        files.write(a, "new a")
        files.write_text(b, "new b")
    assert json.loads(a.read_text()) == "new a" and b.read_text() == "new b"


@pytest.mark.parametrize("content, message", [
    (b"\xff\xfe{}", "not UTF-8"),
    (b"[" * 100_000 + b"]" * 100_000, "nested too deeply"),
    (b"{", "not valid JSON"),
])
def test_unreadable_files_are_named(tmp_path, content, message):
    path = tmp_path / "x.json"
    path.write_bytes(content)
    with pytest.raises(ValueError, match=message) as err:
        files.read(path, "trajectory")
    assert str(path) in str(err.value)
    with pytest.raises(ValueError, match="is a folder"):
        files.read(tmp_path, "trajectory")
    with pytest.raises(FileNotFoundError, match="does not exist"):
        files.read(tmp_path / "none.json", "trajectory")


def test_output_paths_are_checked(tmp_path):
    existing = tmp_path / "file.txt"
    existing.write_text("x")
    with pytest.raises(FileExistsError, match="is a file, expected a folder"):
        files.check_folder(existing)
    with pytest.raises(FileNotFoundError, match="is a file, not a folder"):
        files.check_writable(existing / "metrics.json")
    with pytest.raises(IsADirectoryError):
        files.check_writable(tmp_path)


def test_a_second_writer_of_one_path_is_refused_in_this_process_and_another(tmp_path):
    target = tmp_path / "episodes.rrd"
    lock = files.WriteLock(target, "recording")
    with pytest.raises(FileExistsError, match=f"written by process {os.getpid()}"):
        files.WriteLock(target, "recording")
    code = textwrap.dedent(f"""
        from sidestick_env.base import files
        try:
            files.WriteLock({str(target)!r}, "recording")
        except FileExistsError as exc:
            print(exc)
    """)
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         timeout=60)
    assert f"being written by process {os.getpid()}" in out.stdout, out.stderr
    lock.release()
    files.WriteLock(target, "recording").release()   # free again
    assert leftovers(tmp_path) == []


def test_a_recording_path_has_one_writer_and_a_pid_template_gives_each_its_own(tmp_path):
    """The lock above is what keeps workers of one path apart (the test before shows it
    across processes); here the recorder uses it, and ``{pid}`` names a worker's own file."""
    import gymnasium as gym
    import numpy as np

    from sidestick_env import RerunRecorder
    from sidestick_env.experiments import recording

    shared = tmp_path / "shared.rrd"
    env = RerunRecorder(gym.make("sidestick_env:Sidestick-v0"), shared)
    with pytest.raises(FileExistsError, match="being written by process"):
        RerunRecorder(gym.make("sidestick_env:Sidestick-v0"), shared)
    own = RerunRecorder(gym.make("sidestick_env:Sidestick-v0"), tmp_path / "ep-{pid}.rrd")
    assert own.path == tmp_path / f"ep-{os.getpid()}.rrd"
    for e in (env, own):
        e.reset(seed=0)
        for _ in range(20):
            e.step(np.array([0.1]))
        assert not e.path.exists()   # written beside it until closed
        e.close()
        assert recording.read(e.path)
    assert leftovers(tmp_path) == []
