"""The ``rbpf`` backend: a gmapping-style RBPF with firefly particle optimisation (and rivals).

The paper is "Optimization of Rao Blackwellized Particle Filter SLAM using Firefly
algorithm" (``../shared/papers/rbpf-firefly-gmapping.md``): gmapping (section III.A; Grisetti,
Stachniss & Burgard, IEEE T-RO 23(1), 2007) whose particles are moved, after weighting, by the
improved firefly step of Eq. 8-9 toward the best particle, or by gradient descent or an ant
colony (ACO_R, Socha & Dorigo 2008) — :mod:`backends.rbpf.filter` has the step. A scan is
processed once the robot has moved ``linear_update`` or turned ``angular_update`` since the
last processed one (gmapping's rule; 0 and 0 process every scan). The trajectory is the final
best particle's lineage at every processed step, and between processed steps that pose
composed with the odometry since.
"""

from __future__ import annotations

import logging

import numpy as np

from backends.rbpf.config import RbpfConfig
from backends.rbpf.filter import ParticleFilter, scan_beams
from toolkit import se2
from toolkit.backend import Estimate, OnlineBackend
from toolkit.registry import register_backend
from toolkit.types import Log, Trajectory

logger = logging.getLogger(__name__)


@register_backend("rbpf", config=RbpfConfig, needs={"odometry", "scans"})
class RbpfBackend(OnlineBackend):
    """Rao-Blackwellized particle filter SLAM on an occupancy grid (gmapping + optimiser).

    Estimate: the trajectory at every log step (starting at ``log.initial_pose``), the best
    particle's map (:class:`toolkit.grid.logodds.LogOddsGrid`) as ``grid_map``, and per
    processed step diagnostics: ``steps``, ``n_eff`` (before resampling), ``distinct``
    (distinct ancestors after resampling, "particle degradation"), ``resampled``,
    ``overlap`` (the paper's measure, m, lower is better), ``matched_fraction`` (particles
    whose scan match was used), ``evaluations`` (likelihood evaluations of the optimiser), ``match_evaluations``
    (of the scan matcher) and ``seconds``; ``seed_searches`` (correlative searches run) and
    ``gated_corrections`` (of them, applied by ``seed_search: gated``);
    plus ``distinct_tiles`` / ``referenced_tiles`` (log-odds tiles) and ``held_tile_mib`` /
    ``unshared_tile_mib`` (log-odds and mean-hit tiles) of the maps at the end, and
    ``grid_tiles``, the tiles of one full grid over the mapped area (N full grids hold N times
    that).
    """

    config: RbpfConfig

    def start(self, log: Log, rng: np.random.Generator) -> np.ndarray:
        self.filter = ParticleFilter(self.config, log.initial_pose, rng)
        self._since = np.zeros(3)
        self._last_processed = np.zeros(len(log), np.int64)
        self._relative = np.zeros((len(log), 3))
        local, hit, _ = self._beams(0, log)
        self.filter.first_scan(local, hit)
        self._processed = [0]
        return np.asarray(log.initial_pose, dtype=float).copy()

    def _beams(self, k: int, log: Log):
        scans = log.scans
        return scan_beams(scans.ranges[k], scans.angles, scans.max_range, self.config)

    def step(self, k: int, log: Log) -> np.ndarray:
        c = self.config
        self._since = se2.compose(self._since, log.odometry[k - 1])
        moved = float(np.hypot(self._since[0], self._since[1]))
        if moved >= c.linear_update or abs(float(self._since[2])) >= c.angular_update:
            local, hit, points = self._beams(k, log)
            self.filter.update(k, self._since, local, hit, points)
            self._since = np.zeros(3)
            self._processed.append(k)
        self._last_processed[k] = len(self._processed) - 1
        self._relative[k] = self._since
        best = self.filter.best()
        return se2.compose(self.filter.poses[best], self._since)

    def finish(self, log: Log, trajectory: Trajectory) -> Estimate:
        f = self.filter
        best = f.best()
        lineage = f.lineage(best)
        poses = se2.compose(lineage[self._last_processed], self._relative)
        diag = f.diagnostics
        diagnostics = {
            "processed_steps": len(self._processed), "particles": self.config.particles,
            "optimiser": self.config.optimiser, "proposal": self.config.proposal,
            "steps": diag.steps, "n_eff": diag.n_eff, "distinct": diag.distinct,
            "resampled": diag.resampled, "overlap": diag.overlap,
            "matched_fraction": diag.matched_fraction, "evaluations": diag.evaluations,
            "match_evaluations": diag.match_evaluations,
            "seed_searches": f.seed_evaluations, "gated_corrections": f.gated_corrections,
            "seconds": diag.seconds,
            "mean_n_eff": float(np.mean(diag.n_eff)) if diag.n_eff else None,
            "distinct_tiles": f.maps.distinct_tiles(),
            "referenced_tiles": f.maps.referenced_tiles(),
            "held_tile_mib": f.maps.held_bytes() / 2**20,
            "unshared_tile_mib": f.maps.unshared_bytes() / 2**20,
            "grid_tiles": int(f.maps.tables[0].size),
            "tile_size": self.config.tile_size,
        }
        return Estimate(trajectory=Trajectory(log.stamps, poses), grid_map=f.maps.grid(best),
                        diagnostics=diagnostics)
