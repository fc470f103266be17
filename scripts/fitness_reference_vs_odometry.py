"""Duckett's MC1, MC2 and F of the reference trajectory and of the raw odometry, per shared log.

Usage: python scripts/fitness_reference_vs_odometry.py   (1 of 5 beams, 8 m cut, 10 cm cells)
"""

import numpy as np

from toolkit.config.experiment import CarmenDataset
from toolkit.datapath import resolve_data_path
from toolkit.datasets import load_dataset, registered_datasets
from toolkit.grid import duckett_fitness, prepare_beams

LOGS = ["intel", "aces", "freiburg-079", "fhw", "freiburg-101", "edmonton"]

print("| log | MC1 ref | MC1 odo | MC2 ref | MC2 odo | F ref | F odo | occupied ref | occupied odo |")
print("|---|---:|---:|---:|---:|---:|---:|---:|---:|")
for name in LOGS:
    log = load_dataset(CarmenDataset(**registered_datasets()[name].spec), resolve_data_path())
    beams = prepare_beams(log.scans, beam_step=5, range_cut=8.0)
    poses = np.stack([log.reference.poses, log.dead_reckoning().poses])
    r = duckett_fitness(poses, beams, resolution=0.1, weight=0.3)
    print(f"| {name} | {r.mc1[0]:.0f} | {r.mc1[1]:.0f} | {r.mc2[0]:.0f} | {r.mc2[1]:.0f} | "
          f"{r.f[0]:.1f} | {r.f[1]:.1f} | {r.n_occupied[0]:.0f} | {r.n_occupied[1]:.0f} |")
