"""What each Duckett-GA encoding can reach at best: fit the chromosome to the reference.

Usage: python scripts/duckett_oracle.py intel freiburg-101

Bounded least squares (scipy) of the candidate positions against the reference positions,
for both rotation modes and several bounds. It tells whether a GA result is limited by the
search or by the encoding itself; the GA never sees the reference.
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

def oracle(log, seg, mode, bounds):
    ref = log.reference.poses[:, :2]
    def traj(c):
        return S.candidate_trajectories(log.odometry, log.initial_pose, seg, c, mode)
    def res(c):
        return (traj(c)[0, :, :2] - ref).ravel()
    def jac(c):
        h = 1e-7
        batch = np.vstack([c, c + h * np.eye(len(c))])
        p = traj(batch)[:, :, :2].reshape(len(batch), -1)
        return ((p[1:] - p[0]) / h).T
    x0 = np.zeros(seg.genes)
    r = least_squares(res, x0, jac=jac, bounds=(-bounds, bounds) if bounds is not None else (-np.inf, np.inf), method="trf", max_nfev=200)
    t = Trajectory(log.stamps, traj(r.x)[0])
    return ate(log.reference, t).rmse, r.x

for name in sys.argv[1:] or ["intel", "freiburg-101"]:
    log = load_dataset(CarmenDataset(**registered_datasets()[name].spec), resolve_data_path())
    seg = S.segment_odometry(log.odometry, 3.0)
    print(name, "DR", round(ate(log.reference, log.dead_reckoning()).rmse, 3))
    for mode in S.ROTATION_MODES:
        for b in [0.02, 0.05, 0.1, None]:
            bounds = None if b is None else S.gene_bounds(seg.count, 0.02 if b == 0.02 else b, b)
            e, x = oracle(log, seg, mode, bounds)
            dd, da = x[0::2], x[1::2]
            print(f"  {mode:14s} bound {b}: ATE {e:.3f} m; |dd| p50 {np.median(abs(dd)):.4f} p90 {np.percentile(abs(dd),90):.4f}; |da| p50 {np.median(abs(da)):.4f} p90 {np.percentile(abs(da),90):.4f}")
