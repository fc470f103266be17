"""The front end of the pose graph: key scans, submaps, loop candidates, output.

Plain numpy, no gtsam: which log steps become graph nodes (:func:`select_key_scans`), the
local maps a key scan is matched against (:func:`submap_members`, :func:`submap`,
:func:`voxel_downsample`), which old nodes a new one may close a loop with
(:func:`loop_candidates`) and which loops agree with a neighbour (:func:`supported_loops`),
and the pose of every log step from the key poses
(:func:`interpolate_trajectory`). The matching is in :mod:`.matching`.
"""

from __future__ import annotations

import math

import numpy as np
from scipy.sparse import coo_matrix, diags
from scipy.sparse.csgraph import dijkstra
from scipy.sparse.linalg import spsolve

from toolkit import se2
from toolkit.types import Scans

#: Length given to an edge of length 0, so that the sparse graph keeps it, m.
MIN_EDGE_LENGTH = 1e-6
#: Length of a loop edge in :func:`effective_resistance`: what a loop leaves uncertain, m of
#: travel.
LOOP_EDGE_LENGTH = 1.0


def select_key_scans(odometry: np.ndarray, distance: float, rotation: float) -> np.ndarray:
    """Log steps that become key scans: step 0, then every step where the wheel odometry
    has moved ``distance`` or turned ``rotation`` since the last key scan.

    Parameters
    ----------
    odometry : ndarray, shape (N - 1, 3)
        Increments between consecutive steps, metres and radians.
    distance : float
        Metres.
    rotation : float
        Radians.

    Returns
    -------
    ndarray of int, shape (K,)
        Increasing step indices, starting with 0.
    """
    dead_reckoning = se2.chain(np.zeros(3), odometry)
    keys, last = [0], dead_reckoning[0]
    for k in range(1, len(dead_reckoning)):
        # Sequential by nature (each key depends on the last); one scalar test per step.
        dx, dy, dtheta = se2.between(last, dead_reckoning[k])
        if math.hypot(dx, dy) >= distance or abs(dtheta) >= rotation:
            keys.append(k)
            last = dead_reckoning[k]
    return np.asarray(keys, dtype=np.int64)


def key_scan_points(scans: Scans, keys: np.ndarray) -> list[np.ndarray]:
    """Hit points (M_k, 2) of each key scan in its robot frame, metres."""
    return [scans.points(int(k)) for k in keys]


def voxel_downsample(points: np.ndarray, voxel: float,
                     lattice: np.ndarray | None = None) -> np.ndarray:
    """The mean of the points in each ``voxel`` x ``voxel`` cell, shape (M', 2).

    Cells are ordered by their lattice index, so the result does not depend on the order of
    the input points beyond rounding.

    Parameters
    ----------
    points : ndarray, shape (M, 2)
        Metres.
    voxel : float
        Cell side, metres.
    lattice : ndarray, shape (2,), optional
        Offset of the lattice in x and y, in cells (``[0, 1)``); cell ``(i, j)`` holds the
        points with ``floor(p / voxel + lattice) == (i, j)``. None: the origin is a corner.
    """
    if len(points) == 0:
        return points.reshape(0, 2)
    scaled = points / voxel if lattice is None else points / voxel + lattice
    cells = np.floor(scaled).astype(np.int64)
    cells -= cells.min(axis=0)
    # One int64 key per cell, row-major in (i, j): the order of np.unique(cells, axis=0),
    # without its slow sort of rows.
    keys = cells[:, 0] * (int(cells[:, 1].max()) + 1) + cells[:, 1]
    _, inverse, counts = np.unique(keys, return_inverse=True, return_counts=True)
    sums = np.column_stack([np.bincount(inverse, points[:, 0]), np.bincount(inverse, points[:, 1])])
    return sums / counts[:, None]


def submap_members(travelled: np.ndarray, new: int, recent: int, history: float,
                   step: float) -> np.ndarray:
    """Key scans of the submap a new key scan is matched against.

    The ``recent`` key scans before ``new``, and, reaching back ``history`` metres of travel
    before the oldest of those, one key scan every ``step`` metres.

    Parameters
    ----------
    travelled : ndarray, shape (K,)
        Distance travelled (wheel odometry) up to each key scan, metres, non-decreasing.
    new : int
        The new key scan, ``>= 1``.
    recent : int
    history, step : float
        Metres; ``history = 0`` gives the recent scans only.

    Returns
    -------
    ndarray of int, shape (S,)
        Increasing, all below ``new``.
    """
    first = max(0, new - recent)
    members = np.arange(first, new)
    if history <= 0 or first == 0:
        return members
    targets = travelled[first] - step * np.arange(1, int(history / step) + 1)
    older = np.unique(np.searchsorted(travelled[:first], targets[targets >= 0.0]))
    return np.concatenate([older[older < first], members])


def submap(points: list[np.ndarray], poses: np.ndarray, members: np.ndarray,
           frame: np.ndarray, voxel: float, lattice: np.ndarray | None = None) -> np.ndarray:
    """The hit points of several key scans in the frame of ``frame``, voxel-downsampled.

    Parameters
    ----------
    points : list of ndarray, each (M_k, 2)
        Hit points of every key scan in its own robot frame, metres.
    poses : ndarray, shape (K, 3)
        Current estimate of every key pose.
    members : ndarray of int, shape (S,)
        Key scans that make up the submap.
    frame : ndarray, shape (3,)
        Pose whose frame the submap is expressed in (usually one of the members' poses).
    voxel : float
        Downsampling cell, metres (the matcher's resolution).
    lattice : ndarray, shape (2,), optional
        Offset of the downsampling lattice in ``frame``, in cells (:func:`voxel_downsample`).

    Returns
    -------
    ndarray, shape (P, 2)
    """
    relative = se2.between(frame, poses[members])
    parts = [se2.transform_points(rel, points[m]) for rel, m in zip(relative, members)]
    return voxel_downsample(np.concatenate(parts, axis=0), voxel, lattice)


def graph_distances(n_nodes: int, edges: np.ndarray, lengths: np.ndarray,
                    source: int) -> np.ndarray:
    """Shortest path from ``source`` to every node over the graph's edges, (V,) metres.

    The drift between two nodes grows with the travel that separates them in the graph: an
    odometry edge is as long as the travel it spans, a loop edge all but 0. This bounds the
    search window of a loop between them (``inf`` where no path exists).

    Parameters
    ----------
    n_nodes : int
    edges : ndarray of int, shape (E, 2)
    lengths : ndarray, shape (E,)
        Positive edge lengths, metres.
    source : int
    """
    graph = coo_matrix((np.maximum(lengths, MIN_EDGE_LENGTH), (edges[:, 0], edges[:, 1])),
                       shape=(n_nodes, n_nodes)).tocsr()
    return dijkstra(graph, directed=False, indices=int(source))


def effective_resistance(n_nodes: int, edges: np.ndarray, lengths: np.ndarray, a: int,
                         b: int) -> float:
    """Resistance between nodes ``a`` and ``b`` of the graph as a network of resistors, metres.

    Each edge is a resistor of its length (odometry: the travel it spans; loop:
    :data:`LOOP_EDGE_LENGTH`). For a chain it is the travel between the nodes, as
    :func:`graph_distances`; in a closed loop of length L, two nodes ``s`` apart are
    ``s (L - s) / L`` apart: the variance of a random-walk drift between two nodes of a pose
    graph adds up like this (both sides of a closed loop hold them). Node ``b`` is grounded
    and a unit current is injected at ``a``; the potential at ``a`` is the resistance.
    """
    conductance = 1.0 / np.maximum(lengths, MIN_EDGE_LENGTH)
    i, j = edges[:, 0], edges[:, 1]
    laplacian = coo_matrix((np.r_[-conductance, -conductance], (np.r_[i, j], np.r_[j, i])),
                           shape=(n_nodes, n_nodes)).tocsr()
    laplacian = laplacian + diags(-np.asarray(laplacian.sum(axis=1)).ravel())
    keep = np.flatnonzero(np.arange(n_nodes) != b)
    grounded = laplacian[keep][:, keep].tocsc()
    current = np.zeros(len(keep))
    current[np.searchsorted(keep, a)] = 1.0
    return float(spsolve(grounded, current)[np.searchsorted(keep, a)])


def loop_candidates(poses: np.ndarray, new: int, radius: float | np.ndarray, min_gap: int,
                    count: int, spacing: int) -> np.ndarray:
    """Old key nodes that node ``new`` may close a loop with, nearest first.

    Parameters
    ----------
    poses : ndarray, shape (K, 3)
        Current estimate of the key poses (at least ``new + 1`` rows).
    new : int
        The new node.
    radius : float or ndarray, shape (K,)
        Candidates lie within this distance of ``poses[new]`` (one per node), metres.
    min_gap : int
        ... and are at least this many nodes older.
    count : int
        At most this many are returned.
    spacing : int
        Each is more than this many nodes away from those already picked.

    Returns
    -------
    ndarray of int, shape (C,), C <= count
    """
    old = np.arange(0, new - min_gap + 1)
    if len(old) == 0 or count == 0:
        return old[:0]
    distance = np.hypot(*(poses[old, :2] - poses[new, :2]).T)
    near = old[distance <= np.broadcast_to(radius, (len(poses),))[old]]
    order = near[np.argsort(distance[near], kind="stable")]
    picked: list[int] = []
    for node in order:
        if all(abs(int(node) - p) > spacing for p in picked):
            picked.append(int(node))
            if len(picked) == count:
                break
    return np.asarray(picked, dtype=np.int64)


def supported_loops(edges: np.ndarray, measurements: np.ndarray, is_loop: np.ndarray,
                    poses: np.ndarray, nodes: int, tol_xy: float, tol_theta: float,
                    judged: np.ndarray | None = None) -> np.ndarray:
    """Which loops another loop agrees with, shape (E,) bool (False for the other edges and
    for the loops not ``judged``).

    Loop ``a -> b`` is supported by loop ``a' -> b'`` when ``|a' - a|`` and ``|b' - b|`` are at
    most ``nodes`` and the cycle closes: ``a -> a'`` and ``b' -> b`` taken from ``poses``
    (short stretches of chain, where the estimate is good), ``a' -> b'`` from its
    measurement, and the result within ``tol_xy`` and ``tol_theta`` of the loop's own
    measurement. This is a cluster of loops in the sense of Latif, Cadena & Neira ("Robust
    loop closing over time for pose graph SLAM", IJRR 2013), with a pairwise cycle test in
    place of their cluster-wide one.

    Parameters
    ----------
    edges : ndarray of int, shape (E, 2)
        Node indices ``(a, b)``.
    measurements : ndarray, shape (E, 3)
        Pose of ``b`` in the frame of ``a``, m and rad.
    is_loop : ndarray of bool, shape (E,)
    poses : ndarray, shape (N, 3)
        The current estimate.
    nodes : int
        How far apart, in nodes, the ends of two loops of one cluster may be.
    tol_xy, tol_theta : float
        Cycle tolerance, m and rad.
    judged : ndarray of int, optional
        Edge indices of the loops to judge (every loop may still support them); default
        every loop.
    """
    loops = np.flatnonzero(is_loop)
    a, b = edges[loops, 0], edges[loops, 1]
    found = np.zeros(len(edges), dtype=bool)
    rows = np.arange(len(loops)) if judged is None else np.flatnonzero(np.isin(loops, judged))
    for k in rows.tolist():
        e = loops[k]
        near = np.flatnonzero((np.abs(a - a[k]) <= nodes) & (np.abs(b - b[k]) <= nodes))
        near = near[near != k]
        if near.size == 0:
            continue
        start = se2.between(np.broadcast_to(poses[a[k]], (near.size, 3)), poses[a[near]])
        end = se2.between(poses[b[near]], np.broadcast_to(poses[b[k]], (near.size, 3)))
        predicted = se2.compose(se2.compose(start, measurements[loops[near]]), end)
        miss = se2.between(np.broadcast_to(measurements[e], (near.size, 3)), predicted)
        found[e] = bool(np.any((np.hypot(miss[:, 0], miss[:, 1]) <= tol_xy)
                               & (np.abs(miss[:, 2]) <= tol_theta)))
    return found


def interpolate_trajectory(odometry: np.ndarray, keys: np.ndarray, key_poses: np.ndarray,
                           blend: bool = False) -> np.ndarray:
    """Pose of every log step: its last key pose composed with the odometry since then.

    ``x_k = X_a ⊕ (d_a ⊖ d_k)`` for ``a`` the last key scan at or before ``k`` and ``d`` the
    dead-reckoning chain of the odometry, so a key step gets exactly its key pose. With
    ``blend``, the mismatch ``e = (X_a ⊕ (d_a ⊖ d_b)) ⊖ X_b`` at the next key ``b`` is
    taken out in proportion, ``x_k ⊕ (f_k e^-1)``-like with ``f_k = (k - a) / (b - a)``, so
    that the poses between two keys join both without a jump (steps after the last key
    keep the plain offset).

    Parameters
    ----------
    odometry : ndarray, shape (N - 1, 3)
    keys : ndarray of int, shape (K,)
        Increasing key steps, ``keys[0] == 0``.
    key_poses : ndarray, shape (K, 3)
    blend : bool

    Returns
    -------
    ndarray, shape (N, 3)
    """
    dead_reckoning = se2.chain(np.zeros(3), odometry)
    steps = np.arange(len(dead_reckoning))
    last_key = np.searchsorted(keys, steps, side="right") - 1
    offsets = se2.between(dead_reckoning[keys[last_key]], dead_reckoning)
    poses = se2.compose(key_poses[last_key], offsets)
    if not blend or len(keys) < 2:
        return poses
    predicted = se2.compose(key_poses[:-1], se2.between(dead_reckoning[keys[:-1]],
                                                         dead_reckoning[keys[1:]]))
    mismatch = se2.between(predicted, key_poses[1:])  # in the frame of the predicted key
    inner = last_key < len(keys) - 1
    segment = last_key[inner]
    fraction = (steps[inner] - keys[segment]) / (keys[segment + 1] - keys[segment])
    poses[inner] = se2.compose(poses[inner], fraction[:, None] * mismatch[segment])
    return poses
