"""``sidestick design map`` and ``sidestick design optimize``: :func:`add_commands` adds them to
the ``sidestick`` parser."""

from __future__ import annotations

import argparse
import dataclasses
import sys
import time
from pathlib import Path

from ..base import files
from ..base.args import SEED, real, whole
from ..base.assets import REFERENCE_DESIGN
from .design import DEG, ActuatorDesign


class Progress:
    """Status lines on stderr: rewritten in place on a terminal, milestones only otherwise."""

    def __init__(self, stream=None):
        self.stream = stream or sys.stderr
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)())
        self.width = 0

    def __call__(self, line: str, milestone: bool = False) -> None:
        if self.tty:
            self.stream.write("\r" + line.ljust(self.width))
            self.width = len(line)
            if milestone and line.startswith("done"):
                self.stream.write("\n")
                self.width = 0
        elif milestone:
            self.stream.write(line + "\n")
        self.stream.flush()


def _out_dir(path: str) -> Path:
    return files.check_folder(path, "--out")


def _figures(design: ActuatorDesign, tmap, out: Path, prefix: str) -> list[Path]:
    """Airgap field, Kt over the travel and per-phase torques, 3D against the closed form."""
    import numpy as np

    from . import closed_form, field3d, plots
    from .torque_map import TorqueMap

    theta = tmap.theta
    k3 = field3d.phase_torques(design, theta)
    return [
        plots.airgap_field(design, out / f"{prefix}airgap_field.png"),
        plots.kt_over_travel({"3D magpylib": tmap, "closed form": TorqueMap.closed_form(design)},
                             out / f"{prefix}kt.png"),
        plots.phase_torques(np.asarray(theta), {"3D": k3,
                                                "closed form": closed_form.phase_torques(design,
                                                                                         theta)},
                            out / f"{prefix}phase_torques.png"),
    ]


@files.batched
def cmd_map(args: argparse.Namespace) -> int:
    import numpy as np

    from . import field3d
    from .performance import OperatingPoint, closed_form_kt, evaluate, of_map, report
    from .torque_map import TorqueMap

    design_path = Path(args.design) if args.design else REFERENCE_DESIGN
    design = ActuatorDesign.load(design_path)
    out = _out_dir(args.out)
    t0 = time.perf_counter()
    tmap = TorqueMap.closed_form(design) if args.closed_form else field3d.torque_map(design)
    seconds = time.perf_counter() - t0
    target = tmap.save(out / "torque_map.json")
    kt = tmap.kt(tmap.theta[np.abs(tmap.theta) <= design.travel + 1e-12])
    spec = OperatingPoint().torque_spec
    print(f"design {design_path}: p = {design.pole_pairs}, {design.poles} poles on "
          f"{design.rotor_arc / DEG:g} deg, stator arc {design.stator_arc / DEG:g} deg")
    print(f"torque map by {tmap.method}: {tmap.theta.size} angles over "
          f"+-{tmap.theta[-1] / DEG:g} deg x {tmap.i_q.size} currents, in {seconds:.2f} s")
    print(f"Kt {tmap.kt_nominal:.4f} N m/A (mean over +-{design.travel / DEG:g} deg at rated "
          f"current {tmap.rated_current:.3f} A), rated torque {tmap.rated_torque:.4f} N m "
          f"({100 * (tmap.rated_torque / spec - 1):+.2f} % from {spec:g} N m), ripple "
          f"+-{100 * tmap.ripple:.3f} %, asymmetry max|Kt(t) - Kt(-t)| / Kt = "
          f"{np.abs(kt - kt[::-1]).max() / kt.mean():.1e}")
    print()
    cols = {"closed form": evaluate(design, closed_form_kt(design), model="closed form")}
    if not args.closed_form:
        cols["3D"] = of_map(design, tmap)
    print(report(cols))
    print(f"\nwrote {target} ({tmap.theta.size} x {tmap.i_q.size} grid; records the design "
          f"and {tmap.version})")
    if args.plots:
        for f in _figures(design, tmap, out, ""):
            print(f"wrote {f}")
    return 0


@files.batched
def cmd_optimize(args: argparse.Namespace) -> int:
    import numpy as np

    from . import optimize, plots

    base = ActuatorDesign.load(Path(args.design) if args.design else REFERENCE_DESIGN)
    settings = optimize.Settings(weights=tuple(args.weights), starts=args.starts, seed=args.seed,
                                 max_mass=args.max_mass, confirm=0 if args.no_3d else 3,
                                 fill_box_length=not args.box_inequality)
    out = _out_dir(args.out)
    progress = Progress()
    result = optimize.optimize(settings, base, progress)
    print(optimize.summary(result))
    written = [result.design.save(out / "optimized_design.json"),
               result.torque_map.save(out / "optimized_torque_map.json")]
    if result.model3d is not None:
        written += _figures(result.design, result.torque_map, out, "optimized_")
    if args.sweep:
        weights = list(np.linspace(0.0, 1.0, args.sweep))
        sweep_settings = dataclasses.replace(settings, starts=max(2, settings.starts // 2))
        results = optimize.sweep(weights, sweep_settings, base, progress)
        from ..base.tables import table

        print()
        print(table(["gamma_1", "gamma_2", "p", "poles", "torque N m", "efficiency", "mass kg"],
                    [[f"{g:.3f}", f"{1 - g:.3f}", r.design.pole_pairs, r.design.poles,
                      f"{r.closed_form.torque:.3f}", f"{r.closed_form.efficiency:.4f}",
                      f"{r.design.mass:.3f}"] for g, r in zip(weights, results)]))
        written.append(plots.tradeoff(weights, [r.closed_form.torque for r in results],
                                      [r.closed_form.efficiency for r in results],
                                      out / "tradeoff.png", settings.op.speed))
    print()
    for f in written:
        print(f"wrote {f}")
    return 0


def add_commands(subparsers: argparse._SubParsersAction) -> None:
    """Add ``design map`` and ``design optimize`` to the ``sidestick`` subcommands."""
    dp = subparsers.add_parser("design", help="actuator magnetics: torque map, optimisation")
    dsub = dp.add_subparsers(dest="design_command", required=True)

    mp = dsub.add_parser("map", help="compute a design's torque map (3D magpylib)")
    mp.add_argument("--design", default=None,
                    help=f"design JSON (default: {REFERENCE_DESIGN.name}, the reference)")
    mp.add_argument("--out", default=".", help="folder for torque_map.json (default: .)")
    mp.add_argument("--closed-form", action="store_true",
                    help="use the 2D closed form instead of the 3D model")
    mp.add_argument("--plots", action="store_true",
                    help="also write airgap_field.png, kt.png, phase_torques.png")
    mp.set_defaults(func=cmd_map)

    op = dsub.add_parser("optimize", help="optimise the design (paper eq. 6-10)")
    op.add_argument("--weights", type=real(0.0, 1.0), nargs=2, default=(0.5, 0.5),
                    metavar=("G_TORQUE", "G_EFFICIENCY"),
                    help="gamma_1 (torque) and gamma_2 (efficiency), summing to 1 (eq. 8)")
    op.add_argument("--out", default=".", help="folder for the results (default: .)")
    op.add_argument("--design", default=None,
                    help="design JSON giving the fixed figures (default: the reference)")
    op.add_argument("--starts", type=whole(1, 1000), default=8,
                    help="Sobol starts per pole candidate")
    op.add_argument("--seed", type=SEED, default=0, help="Sobol scrambling seed")
    op.add_argument("--max-mass", type=real(1e-3, 100.0), default=None,
                    help="active-mass limit, kg")
    op.add_argument("--box-inequality", action="store_true",
                    help="keep the stator chord <= L_box instead of = L_box (eq. 3)")
    op.add_argument("--no-3d", action="store_true",
                    help="skip the 3D confirmation (closed form only)")
    op.add_argument("--sweep", type=whole(0, 101), default=0, metavar="N",
                    help="also sweep N weights gamma_1 in [0, 1] and plot the trade-off")
    op.set_defaults(func=cmd_optimize)
