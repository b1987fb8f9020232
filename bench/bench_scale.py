#!/usr/bin/env python3
"""Scaling with the float count: step time, real-time factor, memory, cost of memory effects.

For 1, 2, 5, 10, 20 floats and the convolution and state-space radiation
(plus a constant-coefficient, no-memory baseline) it times headless batch
runs at dt = 0.01 s (min of ``--repeats``, pinned to one core) and prints a
table: step time, real-time factor, radiation arrays (bytes), peak RSS, the
ratio of the step time to the no-memory run (issue 7 targets: <= 1.2
convolution, <= 1.05 state-space) and the radiation's share of the step.

Databases: 1 and 2 floats use the shipped ones; N floats use
``config/hydro/platform_N.nc`` when shipped, otherwise a SYNTHETIC,
TIMING-ONLY database (bench/perf_common.synthetic_platform: two-float
coefficients tiled over N floats) - its numbers are valid for timing only.

    /tmp/venv/bin/python bench/bench_scale.py [--floats 1 2 5 10 20] [--duration 10] [--kernel 30]
"""
from __future__ import annotations

import argparse
import pathlib
import resource
import tempfile
import time

import numpy as np

from perf_common import (NoMemoryRadiation, load_avg, pin_to_one_core, platform_config, real_database_for,
                         synthetic_platform, time_batch, time_call)


def radiation_bytes(rad) -> int:
    return int(sum(v.nbytes for v in vars(rad).values() if isinstance(v, np.ndarray)
                   and v is not getattr(rad, "kernel", None)))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--floats", type=int, nargs="+", default=[1, 2, 5, 10, 20])
    ap.add_argument("--duration", type=float, default=10.0)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--kernel", type=float, default=30.0, help="kernel_duration_s (memory length)")
    args = ap.parse_args(argv)
    print(f"# bench_scale: {pin_to_one_core()}, {load_avg()}; min of {args.repeats} runs of "
          f"{args.duration} s simulated, kernel {args.kernel} s")
    hdr = (f"{'floats':>6} {'db':<10}{'radiation':<13}{'order':>6}{'fit s':>7}{'step us':>10}{'RTF':>8}"
           f"{'rad us':>9}{'share':>7}{'vs no-mem':>10}{'rad MB':>8}{'RSS MB':>8}")
    print(hdr)
    print("-" * len(hdr))
    tmp = pathlib.Path(tempfile.mkdtemp(prefix="wec_bench_scale_"))
    for n in args.floats:
        base = platform_config(n, "convolution", tmp).with_overrides(
            radiation={"kernel_duration_s": args.kernel}, wave={"ramp_s": 5.0})
        db = real_database_for(base)
        label = "shipped"
        if db is None:
            db = synthetic_platform(base)
            label = "SYNTHETIC"
        t_nomem, _, _ = time_batch(base, db, args.duration, args.repeats,
                                   radiation=lambda tw: NoMemoryRadiation(tw.model.db))
        steps = int(round(args.duration / base.simulation.dt_s))
        step0 = t_nomem / steps * 1e6
        print(f"{n:>6} {label:<10}{'none (const)':<13}{0:>6}{0:>7.1f}{step0:>10.1f}{args.duration / t_nomem:>8.0f}"
              f"{0:>9.1f}{0:>6.0f}%{1.0:>10.2f}{0:>8.1f}"
              f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:>8.0f}", flush=True)
        for method in ("convolution", "state_space"):
            cfg = base.with_overrides(radiation={"method": method})
            t0 = time.perf_counter()
            from wec_twin.simulation import Twin
            probe = Twin(cfg, db)
            fit_s = time.perf_counter() - t0
            wall, ts, twin = time_batch(cfg, db, args.duration, args.repeats)
            rad = twin.radiation
            u = np.zeros(rad.n_dof)
            t_rad = time_call(rad.history_force, 500) + time_call(lambda: rad.push(u), 500)
            step = wall / steps * 1e6
            order = rad.order if hasattr(rad, "order") else rad.n_lags
            print(f"{n:>6} {label:<10}{method:<13}{order:>6}{fit_s:>7.1f}{step:>10.1f}{args.duration / wall:>8.0f}"
                  f"{t_rad:>9.1f}{100 * t_rad / step:>6.0f}%{wall / t_nomem:>10.2f}"
                  f"{radiation_bytes(rad) / 1e6:>8.2f}"
                  f"{resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024:>8.0f}", flush=True)
            if hasattr(rad, "fit_error"):
                print(f"{'':>7}{str(rad)}", flush=True)
            del probe
    print("# step us / RTF: run_batch wall per step / simulated per wall time; rad us: history_force + push;")
    print("# vs no-mem: run_batch wall relative to the constant-coefficient run; rad MB: radiation arrays;")
    print("# RSS: peak resident set of this process so far. SYNTHETIC rows are timing-only databases.")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
