"""The ``sidestick`` command line: the top layer (may import every other layer and controllers)."""

from __future__ import annotations

import argparse
import ast
import json
import sys
from pathlib import Path
from typing import Any, Sequence


def _options(pairs: Sequence[str]) -> dict[str, Any]:
    out = {}
    for pair in pairs:
        key, sep, value = pair.partition("=")
        if not sep or not key:
            raise SystemExit(f"--opt {pair!r}: expected KEY=VALUE")
        try:
            out[key] = ast.literal_eval(value)
        except (ValueError, SyntaxError):
            out[key] = value
    return out


def _check_writable(path: Path, what: str) -> None:
    """Fail before any simulation runs if ``path`` cannot be written."""
    from .base.files import check_writable

    try:
        check_writable(path, what)
    except OSError as exc:
        raise ValueError(str(exc)) from None  # main() prints it and exits with status 2


def cmd_scenarios(args: argparse.Namespace) -> int:
    from sidestick_env.scenarios import SCENARIOS

    from .base.tables import table

    print(table(["scenario", "duration s", "axes", "source", "description"],
                [[s.name, f"{s.duration:g}", ",".join(s.axes), s.source, s.description]
                 for s in SCENARIOS.values()]))
    return 0


def cmd_run(args: argparse.Namespace) -> int:
    import gymnasium as gym

    import controllers

    from .base.tables import assumptions_table
    from .experiments import metrics
    from .experiments.episode import run_episode
    from .scenarios import get_scenario

    scenario = get_scenario(args.scenario)
    options = _options(args.opt)
    if args.predictor:
        options["predictor"] = args.predictor
    policy = controllers.make(args.controller, **options)
    if args.json:
        _check_writable(Path(args.json), "--json")
    if args.rrd:
        _check_writable(Path(args.rrd), "--rrd")
    env = gym.make("sidestick_env:Sidestick-v0", scenario=scenario, delay=args.delay)
    traj = run_episode(env, policy, seed=args.seed)
    results = {axis: metrics.compute(traj, axis) for axis in traj.axes}
    print(f"scenario {scenario.name}: {scenario.description}")
    print(f"controller {args.controller}: {json.dumps(traj.meta['policy_params'])}")
    print()
    print(metrics.metrics_table({f"{args.controller} ({axis})": m
                                 for axis, m in results.items()}))
    print()
    print("Figures that shaped these results (source: paper, design notes, or assumed):")
    print(assumptions_table(traj.meta["assumptions"]))
    if args.json:
        from .base.files import write

        write(args.json, traj.to_dict() | {"metrics": results})
        print(f"\nwrote {args.json}")
    if args.rrd:
        from .experiments.recording import record

        name = f"{args.controller}_{args.predictor}" if args.predictor else args.controller
        record(args.rrd, {(scenario.name, name): traj}, name=f"sidestick run {name}")
        print(f"\nwrote {args.rrd} (open with: rerun {args.rrd})")
    return 0


def cmd_compare(args: argparse.Namespace) -> int:
    from .base.tables import assumptions_table, table
    from .experiments import compare, plots
    from .experiments.metrics import metrics_table

    if args.rrd:
        _check_writable(Path(args.rrd), "--rrd")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    _check_writable(out / "metrics.json", "--out")
    show = compare.progress_printer()
    comp = compare.run(args.scenarios, args.controllers, sweep=args.sweep, seed=args.seed,
                       progress=show)
    found = compare.claims(comp)
    offsets = compare.smith_offset() if args.offset else None
    for s in comp.scenarios:
        print(f"\n== {s}: {comp.runs[(s, comp.controllers[0])].scenario.description}")
        print(metrics_table(comp.metrics[s]))
    print("\n== The paper's claims (§4) against this simulation")
    print(table(["claim", "scenario", "paper", "ours", "verdict"],
                [[c.claim, c.scenario, c.paper, c.ours, c.verdict] for c in found]))
    for c in found:
        if c.reason:
            print(f"  - {c.claim} ({c.scenario}): {c.verdict}: {c.reason}")
    if offsets:
        print("\n== Steady offset under a constant load (constant_load scenario, "
              f"w = {next(iter(offsets.values()))['load']:g} N m)")
        print(table(["controller", "predictor", "demand at rest (N m)",
                     "measured r - theta (rad)", "theory (rad)", "t_d w / B (rad)"],
                    [[n, o["predictor"], o["demand_at_rest"], o["offset_measured"],
                      o["offset_theory"], o["t_d_w_over_B"]] for n, o in offsets.items()]))
    if comp.sweep:
        print(f"\n== Robustness: {args.sweep} seeded random episodes per controller")
        print(table(["controller", "mean RMS %", "worst RMS %", "mean RMS vs r(t-t_d) %",
                     "worst RMS vs r(t-t_d) %"],
                    [[c, v["rms_mean"], v["rms_worst"], v["rms_delayed_mean"],
                      v["rms_delayed_worst"]] for c, v in comp.sweep.items()]))
    first = next(iter(comp.runs.values()))
    print("\nFigures that shaped these results (source: paper, design notes, or assumed):")
    print(assumptions_table(first.meta["assumptions"]))
    written = [compare.save(comp, out, found, offsets)] + plots.write_figures(comp, out)
    if args.rrd:
        from .experiments.recording import record

        record(args.rrd, comp.runs, name="sidestick compare")
        written.append(Path(args.rrd))
    print(f"\n{len(comp.runs)} runs in {comp.elapsed:.2f} s; wrote:")
    for path in written:
        print(f"  {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    from .base.params import Timing
    from .magnetics.cli import add_commands

    ap = argparse.ArgumentParser(prog="sidestick", description="Active sidestick simulator")
    sub = ap.add_subparsers(dest="command", required=True)

    sp = sub.add_parser("scenarios", help="list the scenarios")
    sp.set_defaults(func=cmd_scenarios)

    rp = sub.add_parser("run", help="run one episode and print its metrics")
    rp.add_argument("--scenario", default="nominal_step")
    rp.add_argument("--controller", default="lqr")
    rp.add_argument("--predictor", default=None, help="exact, smith or filtered_smith")
    rp.add_argument("--opt", action="append", default=[], metavar="KEY=VALUE",
                    help="controller option, e.g. --opt r=2.0 (repeatable)")
    rp.add_argument("--delay", type=float, default=Timing.delay,
                    help=f"input delay t_d, s (default {Timing.delay:g})")
    rp.add_argument("--seed", type=int, default=0)
    rp.add_argument("--json", default=None, help="write trajectory and metrics here")
    rp.add_argument("--rrd", default=None, help="write a rerun recording (.rrd) here")
    rp.set_defaults(func=cmd_run)

    from .experiments.compare import DEFAULT_CONTROLLERS, DEFAULT_SCENARIOS

    cp = sub.add_parser("compare", help="the paper's controller comparison, claims and figures")
    cp.add_argument("--scenarios", nargs="+", default=list(DEFAULT_SCENARIOS))
    cp.add_argument("--controllers", nargs="+", default=list(DEFAULT_CONTROLLERS))
    cp.add_argument("--out", default="results", help="folder for metrics.json and figures")
    cp.add_argument("--sweep", type=int, default=0, metavar="N",
                    help="also N seeded random episodes per controller")
    cp.add_argument("--no-offset", dest="offset", action="store_false",
                    help="skip the Smith predictor offset study")
    cp.add_argument("--seed", type=int, default=0)
    cp.add_argument("--rrd", default=None, help="also write a rerun recording of every run here")
    cp.set_defaults(func=cmd_compare)

    add_commands(sub)
    return ap


def main(argv: Sequence[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except (ValueError, FileNotFoundError) as exc:
        print(f"sidestick: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
