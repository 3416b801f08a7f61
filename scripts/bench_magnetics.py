"""Benchmark: the magnetics' three speed goals (issue 4), each against its goal.

* a 3D torque map of the reference design (``field3d.torque_map``), median of repeats: < 5 s;
* one closed-form evaluation (``closed_form.torque`` at one angle and current), median of
  blocks: < 100 us; also the optimiser's inner evaluation (closed-form Kt over the travel and the
  performance figures) for reference;
* the default optimisation (``sidestick design optimize`` without writing files), once: < 60 s.

``--checks`` also prints the accuracy figures behind the model: Cuboid against CylinderSegment
and the closed form on a full ring, getFT against the Lorentz quadrature on a coil, and the 3D
phase torque against a filament model.

    python scripts/bench_magnetics.py [--repeats 3] [--checks]
"""

from __future__ import annotations

import argparse
import statistics
import time

import numpy as np

from sidestick_env import paths
from sidestick_env.magnetics import ActuatorDesign, closed_form, field3d, optimize, performance


def median_seconds(fn, repeats: int, calls: int = 1) -> float:
    """Median over ``repeats`` blocks of the mean cost of one of ``calls`` calls, s."""
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        for _ in range(calls):
            fn()
        times.append((time.perf_counter() - t0) / calls)
    return statistics.median(times)


def line(what: str, seconds: float, goal: float, unit: str = "s") -> str:
    scale = {"s": 1.0, "us": 1e6}[unit]
    verdict = "meets" if seconds < goal else "MISSES"
    return (f"{what:<58} {seconds * scale:10.3f} {unit}   goal < {goal * scale:g} {unit}   "
            f"ratio {seconds / goal:.3f}  {verdict}")


def checks(d: ActuatorDesign) -> None:
    import magpylib as magpy

    print("\naccuracy checks")
    n = 512
    phi = np.arange(n) / n * 2 * np.pi
    r = d.winding_radius
    pts = np.stack([r * np.cos(phi), r * np.sin(phi), np.zeros(n)], axis=1)
    for arc in ("inner", "outer"):
        ring = field3d.halbach_magnets(d, arc, full_ring=True, length=4.0)
        t0 = time.perf_counter()
        b = field3d.radial_component(magpy.getB(ring, pts), pts)
        t_cub = time.perf_counter() - t0
        a_cub = -np.fft.rfft(b)[d.pole_pairs].imag * 2 / n
        # the same ring of exact CylinderSegments
        cyl = magpy.Collection()
        w = field3d.segment_width(d)
        r1, r2 = field3d.arc_radii(d, arc)
        br = closed_form.remanence(d)
        for c, (mr, mt) in zip(field3d.segment_centres(d, True),
                               field3d.polarisation(d, arc, field3d.segment_centres(d, True))):
            pol = br * np.array([mr * np.cos(c) - mt * np.sin(c), mr * np.sin(c) + mt * np.cos(c),
                                 0.0])
            cyl.add(magpy.magnet.CylinderSegment(
                dimension=(r1, r2, 4.0, np.degrees(c - w / 2), np.degrees(c + w / 2)),
                polarization=pol))
        t0 = time.perf_counter()
        b = field3d.radial_component(magpy.getB(cyl, pts), pts)
        t_cyl = time.perf_counter() - t0
        a_cyl = -np.fft.rfft(b)[d.pole_pairs].imag * 2 / n
        a_cf = closed_form.radial_field(d, np.array([r]), arc)[0]
        print(f"  full ring, {arc} arc, fundamental at r = {r * 1e3:g} mm: closed form "
              f"{a_cf:.5f} T, Cuboid {a_cub:.5f} T ({100 * (a_cub / a_cf - 1):+.3f} %), "
              f"CylinderSegment {a_cyl:.5f} T ({100 * (a_cyl / a_cf - 1):+.1e} %); "
              f"CylinderSegment/Cuboid time {t_cyl / t_cub:.0f}x")
    mags = field3d.halbach_magnets(d, theta=0.03)
    v = field3d.coil_vertices(d, band=12)
    coil = magpy.current.Polyline(vertices=v, current=1.0)
    _, t_ft = magpy.getFT(mags, coil, pivot=(0.0, 0.0, 0.0), meshing=4000)
    t_lz = field3d.polyline_torque(mags, v, 1.0, n_gauss=8)
    print(f"  coil torque: getFT {t_ft[2]:.6e} N m, Lorentz quadrature {t_lz[2]:.6e} N m, "
          f"difference {abs(t_ft[2] / t_lz[2] - 1):.1e}")
    theta = 0.05
    grid = field3d.phase_torques(d, np.array([theta]))[0]
    for k in range(3):
        fil = field3d.filament_phase_torque(d, k, theta)
        print(f"  phase {'ABC'[k]} at {np.degrees(theta):.2f} deg: 3D grid {grid[k]:.5f} N m/A, "
              f"filaments (3 x 4 per band) {fil:.5f} N m/A ({100 * (fil / grid[k] - 1):+.3f} %)")
    nq = field3d.torque_map(d, quad=field3d.Quadrature(end_windings=False))
    full = field3d.torque_map(d)
    print(f"  end windings: Kt {full.kt_nominal:.4f} N m/A with, {nq.kt_nominal:.4f} without "
          f"({100 * (nq.kt_nominal / full.kt_nominal - 1):+.2f} %)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--checks", action="store_true", help="also print the accuracy checks")
    args = ap.parse_args()
    d = ActuatorDesign.load(paths.REFERENCE_DESIGN)

    field3d.torque_map(d)  # warm up imports and caches
    t_map = median_seconds(lambda: field3d.torque_map(d), args.repeats)
    tm = field3d.torque_map(d)
    i = d.rated_current
    closed_form.torque(d, 0.1, i)
    t_cf = median_seconds(lambda: closed_form.torque(d, 0.1, i), 15, 200)
    t_kt = median_seconds(lambda: closed_form.torque(d, np.linspace(-0.26, 0.26, 121), i), 15, 100)
    t_inner = median_seconds(lambda: performance.evaluate(d, performance.closed_form_kt(d)), 15,
                             200)
    t0 = time.perf_counter()
    result = optimize.optimize(optimize.Settings())
    t_opt = time.perf_counter() - t0

    print(f"reference design: 3D map Kt {tm.kt_nominal:.4f} N m/A, rated torque "
          f"{tm.rated_torque:.4f} N m, ripple +-{100 * tm.ripple:.3f} %")
    print(line("3D torque map of the reference design (161 angles)", t_map, 5.0))
    print(line("one closed-form evaluation (torque at one angle)", t_cf, 100e-6, "us"))
    print(f"{'  closed-form torque at 121 angles (one call)':<58} {t_kt * 1e6:10.1f} us")
    print(f"{'  optimiser inner evaluation (Kt over travel + figures)':<58} "
          f"{t_inner * 1e6:10.1f} us")
    print(line("default optimisation (8 candidates x 8 starts, 3D confirm)", t_opt, 60.0))
    p = result.model3d or result.closed_form
    print(f"  optimum: p = {result.design.pole_pairs}, {result.design.poles} poles, torque "
          f"{p.torque:.3f} N m, efficiency {p.efficiency:.4f}, mass {result.design.mass:.3f} kg, "
          f"{result.evaluations} closed-form evaluations")
    if args.checks:
        checks(d)


if __name__ == "__main__":
    main()
