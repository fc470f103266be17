"""The one-off figures of docs/landmark-slam.md that no experiment or benchmark prints.

Usage: OPENBLAS_NUM_THREADS=1 python scripts/landmark_checks.py

1. The feature extractor on the shared CARMEN logs: features per scan (mean), the share of
   scans with none, and ms per scan for ``extract_landmarks`` over the whole log (best of 3).
2. Victoria Park's batch reference: LM from dead reckoning against LM after the iSAM2 pass
   (graph error, iterations, seconds), and the RMS range and bearing residuals of the
   sightings at the reference against their stated standard deviations.
3. The EKF's two updates on office-loop: the largest difference between the trajectories and
   landmark maps of ``update: filterpy`` and ``update: sparse``.
"""

from __future__ import annotations

import time

import numpy as np

from toolkit import se2
from toolkit.datasets import shared_carmen_log
from toolkit.landmarks import model
from toolkit.landmarks.extract import extract_landmarks

LOGS = ("intel", "aces", "fhw", "freiburg-101", "edmonton", "freiburg-079")


def extractor_figures() -> None:
    print("log | features/scan | scans without | ms/scan")
    for name in LOGS:
        log = shared_carmen_log(f"{name}-corrected.log.gz", "scripts/landmark_checks.py")
        best = np.inf
        for _ in range(3):
            start = time.perf_counter()
            obs = extract_landmarks(log.scans)
            best = min(best, time.perf_counter() - start)
        per_scan = np.bincount(obs.step, minlength=len(log))
        print(f"{name} | {per_scan.mean():.2f} | {np.mean(per_scan == 0):.1%} | "
              f"{1e3 * best / len(log):.2f}")


def victoria_figures() -> None:
    import gtsam

    from toolkit.io import read_victoria_park
    from toolkit.landmarks.smoother import smooth_landmark_log

    log = read_victoria_park(gtsam.findExampleDataFile("victoria_park.txt"))
    for init in ("odometry", "incremental"):
        s = smooth_landmark_log(log, initialisation=init)
        print(f"LM from {init}: error {s.initial_error:.6g} -> {s.final_error:.6g}, "
              f"{s.iterations} iterations, {s.seconds:.2f} s")
    marks = dict(zip(s.landmark_ids.tolist(), s.landmark_xy))
    obs = log.landmarks
    predicted = np.array([model.observe(s.trajectory.poses[k], marks[int(i)][None])[0]
                          for k, i in zip(obs.step, obs.ids)])
    res_r = obs.ranges - predicted[:, 0]
    res_b = se2.wrap_angle(obs.bearings - predicted[:, 1])
    print(f"residual RMS: range {np.sqrt(np.mean(res_r**2)):.3f} m, bearing "
          f"{np.sqrt(np.mean(res_b**2)):.4f} rad; stated std (median): range "
          f"{np.median(np.sqrt(obs.covariance[:, 0, 0])):.3f} m, bearing "
          f"{np.median(np.sqrt(obs.covariance[:, 1, 1])):.4f} rad")


def ekf_update_agreement() -> None:
    from backends.ekf import EkfBackend, EkfConfig
    from toolkit.sim import SimulationConfig, simulate

    log = simulate("office-loop", 1, SimulationConfig())
    a = EkfBackend(EkfConfig()).run(log, np.random.default_rng(0))
    b = EkfBackend(EkfConfig(update="sparse")).run(log, np.random.default_rng(0))
    print(f"EKF filterpy vs sparse on office-loop: poses differ by at most "
          f"{np.abs(a.trajectory.poses - b.trajectory.poses).max():.2g}, landmarks by "
          f"{np.abs(a.landmarks - b.landmarks).max():.2g}")


if __name__ == "__main__":
    extractor_figures()
    victoria_figures()
    ekf_update_agreement()
