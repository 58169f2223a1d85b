"""Benchmark of the Python bindings (run after `pip install ./python`):

    python python/bench.py [--json]

- batch: a (10^5, 3) batch along the zhang2018-regular trajectory (tiled), coupled friction,
  all cores and one thread; best of 7 wall-clock times, s.
- single: one state per call (numpy (3,) inputs, coupled friction), median over 7 rounds of
  2·10^4 calls, µs per call; the overhead is that minus the solver's own time per sample
  (the one-thread batch time / 10^5).
Goals (issue): batch ≤ 0.1 s on 2 cores; overhead ≤ 2 µs.
"""

import json
import os
import statistics
import sys
import time

import numpy as np

import rps3


def best(f, repeat=7):
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        f()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def main() -> int:
    robot = rps3.Robot.preset("zhang2018-regular")
    traj = robot.trajectory()
    n = 100_000
    k = -(-n // len(traj["t"]))
    X, Xd, Xdd = (np.ascontiguousarray(np.tile(traj[c], (k, 1))[:n]) for c in ("X", "Xd", "Xdd"))
    assert robot.inverse(X, Xd, Xdd, raise_on_error=True).ok.all()
    batch_all = best(lambda: robot.inverse(X, Xd, Xdd))
    batch_one = best(lambda: robot.inverse(X, Xd, Xdd, threads=1))
    x, xd, xdd = X[300].copy(), Xd[300].copy(), Xdd[300].copy()
    calls = 20_000

    def singles():
        inv = robot.inverse
        for _ in range(calls):
            inv(x, xd, xdd)

    def singles_tau():
        inv = robot.inverse
        for _ in range(calls):
            inv(x, xd, xdd).tau

    rounds = [best(singles, 1) / calls for _ in range(7)]
    per_call = statistics.median(rounds)
    per_call_tau = statistics.median(best(singles_tau, 1) / calls for _ in range(7))
    solve = batch_one / n
    res = {
        "cpus": os.cpu_count(),
        "batch_samples": n,
        "batch_all_cores_s": batch_all,
        "batch_one_thread_s": batch_one,
        "batch_speedup": batch_one / batch_all,
        "solver_ns_per_sample": solve * 1e9,
        "single_call_us": per_call * 1e6,
        "single_call_with_tau_access_us": per_call_tau * 1e6,
        "single_overhead_us": (per_call - solve) * 1e6,
    }
    if "--json" in sys.argv:
        print(json.dumps(res, indent=2))
    else:
        print(f"(10^5, 3) batch, coupled friction: {batch_all * 1e3:.1f} ms on {os.cpu_count()} cores "
              f"({batch_one * 1e3:.1f} ms on one thread, speedup {batch_one / batch_all:.2f}); goal ≤ 100 ms")
        print(f"solver alone: {solve * 1e9:.0f} ns per sample")
        print(f"single state: {per_call * 1e6:.2f} µs per call ({per_call_tau * 1e6:.2f} µs reading .tau), "
              f"overhead {(per_call - solve) * 1e6:.2f} µs; goal ≤ 2 µs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
