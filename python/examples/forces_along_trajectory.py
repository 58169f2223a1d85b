"""Drive forces with and without friction along a built-in robot's trajectory.

    python python/examples/forces_along_trajectory.py [PRESET] [--plot forces.png]

Loads the preset, samples its trajectory, computes the drive forces by the real-time solver
(frictionless, the paper's one-pass friction, coupled friction) in three batch calls, prints
the peak and RMS of each leg's force and the friction effect, and plots τ over time with
matplotlib when it is installed and --plot is given. No Jupyter needed.
"""

import argparse
import sys

import numpy as np

import rps3


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("preset", nargs="?", default="zhang2018-regular")
    ap.add_argument("--plot", metavar="PNG", help="write a plot of τ(t) (needs matplotlib)")
    args = ap.parse_args()

    robot = rps3.Robot.preset(args.preset)
    traj = robot.trajectory()  # t (N,) s; X, Xd, Xdd (N, 3): x, z (m), θ (rad) and rates
    runs = {
        c: robot.inverse(traj["X"], traj["Xd"], traj["Xdd"], coupling=c)
        for c in ("none", "one-pass", "coupled")
    }
    ideal = runs["none"].tau
    print(f"robot {robot.name}: {len(traj['t'])} samples over {traj['t'][-1]:.3f} s")
    for c, r in runs.items():
        failed = len(r.failures)
        peak = np.nanmax(np.abs(r.tau), axis=0)
        rms = np.sqrt(np.nanmean(r.tau**2, axis=0))
        effect = np.nanmax(np.abs(r.tau - ideal), axis=0) / np.nanmax(np.abs(ideal), axis=0)
        print(
            f"  {c:9s} peak |τ| = {np.array2string(peak, precision=1)} N, "
            f"RMS = {np.array2string(rms, precision=1)} N, "
            f"friction effect (max |τ − τ0| / max |τ0|) = {np.array2string(100 * effect, precision=1)} %"
            + (f", {failed} failed samples (first: {next(iter(r.failures.values()))})" if failed else "")
        )
    if args.plot:
        try:
            import matplotlib

            matplotlib.use("Agg")
            import matplotlib.pyplot as plt
        except ImportError:
            print("matplotlib is not installed: pip install matplotlib", file=sys.stderr)
            return 1
        fig, axes = plt.subplots(3, 1, sharex=True, figsize=(7, 7))
        for n, ax in enumerate(axes):
            ax.plot(traj["t"], ideal[:, n], color="0.4", label="frictionless")
            ax.plot(traj["t"], runs["one-pass"].tau[:, n], "--", label="one-pass friction")
            ax.plot(traj["t"], runs["coupled"].tau[:, n], label="coupled friction")
            ax.set_ylabel(f"τ{n + 1} (N)")
            ax.grid(alpha=0.3)
        axes[0].legend(loc="best", fontsize="small")
        axes[-1].set_xlabel("t (s)")
        fig.suptitle(f"{robot.name}: drive forces (τ > 0 pushes the rod out)")
        fig.tight_layout()
        fig.savefig(args.plot, dpi=150)
        print(f"wrote {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
