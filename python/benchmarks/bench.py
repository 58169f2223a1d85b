"""Benchmark of the Python bindings (run after `pip install ./python`):

    python python/benchmarks/bench.py [--json] [--cpu-time]

- batch: a (10^5, 3) batch along the zhang2018-regular trajectory (tiled), coupled friction,
  all cores and one thread; best of 7 wall-clock times, s.
- single: one state per call (numpy (3,) inputs, coupled friction), median over 7 rounds of
  2·10^4 calls, µs per call; the overhead is that minus the solver's own time per sample
  (the one-thread batch time / 10^5).
Goals (issue): batch ≤ 0.1 s on 2 cores; overhead ≤ 2 µs. With --cpu-time every figure is CPU
time (process_time) instead of wall time, for a machine shared with other work.
"""

import json
import os
import statistics
import sys
import time

import numpy as np

import rps3


CLOCK = time.perf_counter


def best(f, repeat=7):
    ts = []
    for _ in range(repeat):
        t0 = CLOCK()
        f()
        ts.append(CLOCK() - t0)
    return min(ts)


def main() -> int:
    global CLOCK
    if "--cpu-time" in sys.argv:
        # CPU time instead of wall time: on a shared, loaded machine the wall time measures the
        # other tenants too. process_time sums every thread of the process, so a batch's figure
        # is its total CPU time; divided by the cores it used it is the wall time on idle cores.
        CLOCK = time.process_time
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
    res["clock"] = "cpu" if CLOCK is time.process_time else "wall"
    if res["clock"] == "cpu":
        res["batch_all_cores_cpu_s_per_core"] = batch_all / (os.cpu_count() or 1)
    if "--json" in sys.argv:
        print(json.dumps(res, indent=2))
    else:
        if res["clock"] == "cpu":
            print(f"(10^5, 3) batch, coupled friction: {batch_all * 1e3:.1f} ms CPU on {os.cpu_count()} cores "
                  f"= {res['batch_all_cores_cpu_s_per_core'] * 1e3:.1f} ms per core "
                  f"({batch_one * 1e3:.1f} ms CPU on one thread); goal ≤ 100 ms wall")
        else:
            print(f"(10^5, 3) batch, coupled friction: {batch_all * 1e3:.1f} ms on {os.cpu_count()} cores "
                  f"({batch_one * 1e3:.1f} ms on one thread, speedup {batch_one / batch_all:.2f}); goal ≤ 100 ms")
        print(f"solver alone: {solve * 1e9:.0f} ns per sample")
        print(f"single state: {per_call * 1e6:.2f} µs per call ({per_call_tau * 1e6:.2f} µs reading .tau), "
              f"overhead {(per_call - solve) * 1e6:.2f} µs; goal ≤ 2 µs")
    return 0


if __name__ == "__main__":
    sys.exit(main())
