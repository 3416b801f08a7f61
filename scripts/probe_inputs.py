"""Probe: the command line's bad inputs as real processes, and recordings from two processes.

Runs every case of ``tests/test_cli_errors.py`` (``USER_ERRORS``) as ``python -m
sidestick_env.cli ...`` in a scratch folder and checks what a user sees: exit status 2, one
line on stderr, no traceback. Then starts two processes that record an episode to one ``.rrd``
path (one must be refused while the other writes, and the file must read back) and two with
``{pid}`` in the path (each its own file). Prints one row per case and a summary; exits 1 if
any case failed.

    python scripts/probe_inputs.py [--jobs 2]
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import subprocess
import sys
import tempfile
import textwrap
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def catalogue():
    spec = importlib.util.spec_from_file_location("cases", ROOT / "tests" / "test_cli_errors.py")
    cases = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(cases)
    return cases


def run_cli(argv: list[str], cwd: Path) -> tuple[int, str]:
    env = dict(os.environ, OPENBLAS_NUM_THREADS="1")
    env.setdefault("MUJOCO_GL", "egl")
    out = subprocess.run([sys.executable, "-m", "sidestick_env.cli", *argv], cwd=cwd,
                         capture_output=True, text=True, env=env, timeout=600)
    return out.returncode, out.stderr


WORKER = textwrap.dedent("""
    import sys, gymnasium as gym, numpy as np
    import sidestick_env
    from sidestick_env import RerunRecorder

    def episode(path, hold):
        env = RerunRecorder(gym.make("sidestick_env:Sidestick-v0"), path)
        print("ready", flush=True)
        env.reset(seed=0)
        for _ in range(50):
            env.step(np.array([0.1]))
        if hold:
            sys.stdin.readline()
        env.close()

    try:
        episode(sys.argv[1], True)
    except FileExistsError as exc:
        print("refused:", exc, flush=True)
    episode(sys.argv[2], False)
""")


def two_recorders(tmp: Path) -> list[tuple[str, bool, str]]:
    from sidestick_env.experiments import recording

    script = tmp / "worker.py"
    script.write_text(WORKER)
    shared, template = tmp / "shared.rrd", tmp / "ep-{pid}.rrd"
    pair = [subprocess.Popen([sys.executable, str(script), str(shared), str(template)],
                             stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True) for _ in range(2)]
    first = [w.stdout.readline().strip() for w in pair]
    for w in pair:
        w.communicate("\n", timeout=300)
    refused = sorted(line.split()[0] for line in first if line) == ["ready", "refused:"]
    readable = bool(recording.read(shared))
    own = sorted(tmp.glob("ep-*.rrd"))
    return [("two writers, one path: one refused by name", refused, next(
                (line for line in first if line.startswith("refused")), "")[:100]),
            ("two writers, one path: the file reads back", readable, str(shared)),
            ("two writers, {pid} path: each its own file", len(own) == 2 and all(
                recording.read(p) for p in own), ", ".join(p.name for p in own))]


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    cases = catalogue()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        made = cases.paths(tmp)
        argvs = [[a.format(**made) for a in argv] for argv in cases.USER_ERRORS]
        with ThreadPoolExecutor(args.jobs) as pool:
            results = list(pool.map(lambda a: run_cli(a, tmp), argvs))
        for argv, (status, err) in zip(argvs, results):
            lines = err.strip().splitlines()
            ok = status == 2 and len(lines) == 1 and "Traceback" not in err
            rows.append((" ".join(argv).replace(str(tmp), "TMP") or "(no arguments)", ok,
                         f"{status}: {lines[-1] if lines else ''}"[:110]))
        rows += two_recorders(tmp)
    failed = [r for r in rows if not r[1]]
    for case, ok, what in rows:
        print(f"{'ok ' if ok else 'BAD'} {case:<58} {what}")
    cli = len(cases.USER_ERRORS)
    print(f"\n{len(rows)} cases ({cli} command lines, {len(rows) - cli} recording checks): "
          f"{len(rows) - len(failed)} as they should be, {len(failed)} not")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
