"""Spatial gating for large frames (numpy/scipy): candidate pairs and their components.

All-pairs distances cost O(M·T); at a thousand objects a frame that dominates. A k-d tree over
the tracks' predicted positions finds the pairs within σ in near-linear time, and the optimal
assignment decomposes over the connected components of the bipartite candidate graph (no
edge joins two components, so matching each alone gives the global optimum — the same set
as one matrix whenever the optimum is unique). robmot/_fast/ does the same with a
uniform grid inside numba; this is the scipy version the numpy backend uses at scale.
"""
from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from robmot._typing import FloatArray, IndexArray
from robmot.assignment import MAX_CANDIDATES, greedy_pairs, solve_block, within

# query a hair beyond σ, then keep the pairs whose np.hypot is ≤ σ: exactly the pairs the
# dense matrix of robmot/association.py keeps, whatever the tree's own rounding
_MARGIN = 1.0 + 1e-9


def candidate_pairs(det_xy: FloatArray, trk_xy: FloatArray, sigma: float,
                    bounds: str = "paper") -> tuple[IndexArray, IndexArray, FloatArray]:
    """(det, trk, distance) of every pair with hypot ≤ σ (< σ with bounds="code"), sorted
    detection-major (then track), the order a row-major scan of the dense matrix visits them."""
    from scipy.spatial import cKDTree

    ok_d = np.flatnonzero(np.isfinite(det_xy).all(axis=1))
    ok_t = np.flatnonzero(np.isfinite(trk_xy).all(axis=1))
    if ok_d.size == 0 or ok_t.size == 0:
        e = np.zeros(0, dtype=np.intp)
        return e, e, np.zeros(0)
    tree_t = cKDTree(trk_xy[ok_t])
    tree_d = cKDTree(det_xy[ok_d])
    sp = tree_d.sparse_distance_matrix(tree_t, sigma * _MARGIN, output_type="ndarray")
    d, t = ok_d[sp["i"]], ok_t[sp["j"]]
    dist = np.hypot(det_xy[d, 0] - trk_xy[t, 0], det_xy[d, 1] - trk_xy[t, 1])
    keep = within(dist, sigma, bounds)
    d, t, dist = d[keep], t[keep], dist[keep]
    # each detection keeps its MAX_CANDIDATES nearest tracks (ties: the lower track index)
    by_dist = np.lexsort((t, dist, d))
    first = np.searchsorted(d[by_dist], d[by_dist], side="left")
    near = by_dist[np.arange(by_dist.size) - first < MAX_CANDIDATES]
    d, t, dist = d[near], t[near], dist[near]
    order = np.lexsort((t, d))
    return d[order], t[order], dist[order]


def components(d: IndexArray, t: IndexArray, n_det: int, n_trk: int) -> NDArray[np.int32]:
    """Component label of each pair in the bipartite graph (detections, then tracks)."""
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    n = n_det + n_trk
    g = coo_matrix((np.ones(d.size), (d, n_det + t)), shape=(n, n))
    label: NDArray[np.int32]           # scipy's labels are int32
    _, label = connected_components(g, directed=False)
    return label[d]


def associate_sparse(det_xy: FloatArray, trk_xy: FloatArray, sigma: float,
                     method: str = "hungarian", cost: str = "clipped",
                     bounds: str = "paper") -> tuple[IndexArray, IndexArray]:
    """robmot.association.associate on candidate pairs: the same matches, near-linear cost."""
    d, t, dist = candidate_pairs(det_xy, trk_xy, sigma, bounds)
    if d.size == 0:
        return d, t
    if method == "greedy":
        return greedy_pairs(d, t, dist)
    label = components(d, t, det_xy.shape[0], trk_xy.shape[0])
    order = np.argsort(label, kind="stable")
    cuts = np.flatnonzero(np.diff(label[order])) + 1
    out_d, out_t = [], []
    for idx in np.split(order, cuts):
        rows, r_inv = np.unique(d[idx], return_inverse=True)
        cols, c_inv = np.unique(t[idx], return_inverse=True)
        sub = np.full((rows.size, cols.size), np.inf)
        sub[r_inv, c_inv] = dist[idx]
        r, c = solve_block(sub, within(sub, sigma, bounds), sigma, cost)
        out_d.append(rows[r])
        out_t.append(cols[c])
    return np.concatenate(out_d), np.concatenate(out_t)
