"""What each Duckett-GA encoding can reach at best: fit the chromosome to the reference.

Usage: python scripts/duckett_oracle.py intel freiburg-101

Bounded least squares (scipy) of the candidate positions against the reference positions, for
both rotation modes and several bounds. It tells whether a GA result is limited by the search
or by the encoding itself; the GA never sees the reference.
"""

import sys

import numpy as np
from scipy.optimize import least_squares

from backends.duckett_ga import segments as S
from evaluation.ate import ate
from toolkit.config.experiment import CarmenDataset
from toolkit.datapath import resolve_data_path
from toolkit.datasets import load_dataset, registered_datasets
from toolkit.types import Trajectory

BOUNDS = [0.02, 0.05, 0.1, None]


def oracle(log, seg, mode, bounds):
    """Best chromosome for the reference (bounded LSQ) and the ATE it reaches."""
    ref = log.reference.poses[:, :2]

    def traj(c):
        return S.candidate_trajectories(log.odometry, log.initial_pose, seg, c, mode)

    def residuals(c):
        return (traj(c)[0, :, :2] - ref).ravel()

    def jacobian(c, h=1e-7):
        batch = np.vstack([c, c + h * np.eye(len(c))])
        p = traj(batch)[:, :, :2].reshape(len(batch), -1)
        return ((p[1:] - p[0]) / h).T

    limits = (-bounds, bounds) if bounds is not None else (-np.inf, np.inf)
    fit = least_squares(residuals, np.zeros(seg.genes), jac=jacobian, bounds=limits,
                        method="trf", max_nfev=200)
    return ate(log.reference, Trajectory(log.stamps, traj(fit.x)[0])).rmse, fit.x


def main(names):
    for name in names:
        log = load_dataset(CarmenDataset(**registered_datasets()[name].spec), resolve_data_path())
        seg = S.segment_odometry(log.odometry, 3.0)
        print(name, "DR", round(ate(log.reference, log.dead_reckoning()).rmse, 3))
        for mode in S.ROTATION_MODES:
            for b in BOUNDS:
                bounds = None if b is None else S.gene_bounds(seg.count, b, b)
                error, x = oracle(log, seg, mode, bounds)
                dd, da = np.abs(x[0::2]), np.abs(x[1::2])
                print(f"  {mode:14s} bound {b}: ATE {error:.3f} m; |dd| p50 {np.median(dd):.4f}"
                      f" p90 {np.percentile(dd, 90):.4f}; |da| p50 {np.median(da):.4f}"
                      f" p90 {np.percentile(da, 90):.4f}")


if __name__ == "__main__":
    main(sys.argv[1:] or ["intel", "freiburg-101"])
