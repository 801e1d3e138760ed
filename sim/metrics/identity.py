"""TrackEval's Identity metric (IDF1, IDP, IDR and their counts), computed exactly but without
its dense (G + T)² assignment.

TrackEval 1.3.0's ``Identity.eval_sequence`` builds two (G + T) x (G + T) cost matrices for G
label ids and T track ids of a sequence and runs one Hungarian assignment on their sum: cubic
in G + T. On 1,700 label ids and 6,800 track ids that is 8,500² doubles (1.1 GB for the two)
and a 335 s assignment; by the 264 k ids of a 15 MB file it is beyond any machine.

The same optimum, exactly: with m[g, t] the frames in which label id g and track id t match
(similarity >= threshold), TrackEval's cost of pairing g with t is (n_g − m) + (n_t − m) and of
leaving either unpaired n_g or n_t, so every assignment costs Σ n_g + Σ n_t − 2 Σ_pairs m[g, t]
and the optimum is the maximum-weight matching on m: IDTP = max Σ m, IDFN = Σ n_g − IDTP,
IDFP = Σ n_t − IDTP. Only pairs with m > 0 can add to it, so the matching splits into the
connected components of the bipartite graph of those pairs, each solved by its own (small)
assignment: the cost is that of the largest component, not of all ids. The counts are
integers, so the result equals TrackEval's to the last digit (tests/sim/kitti/test_eval_kitti.py,
tests/system/test_faults_silent.py).
"""
from __future__ import annotations

import numpy as np


def identity_counts(data: dict, threshold: float) -> tuple[int, int, int]:
    """(IDTP, IDFN, IDFP) of one sequence in TrackEval's ``data`` layout."""
    # start-up: scipy.optimize, scipy.sparse are slow to import
    from scipy.optimize import linear_sum_assignment
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    G, T = int(data["num_gt_ids"]), int(data["num_tracker_ids"])
    n_gt, n_tr = int(data["num_gt_dets"]), int(data["num_tracker_dets"])
    rows, cols = [], []
    for sim, g_ids, t_ids in zip(
        data["similarity_scores"], data["gt_ids"], data["tracker_ids"], strict=False
    ):
        mg, mt = np.nonzero(np.greater_equal(sim, threshold))
        rows.append(np.asarray(g_ids)[mg])
        cols.append(np.asarray(t_ids)[mt])
    r = np.concatenate(rows).astype(np.int64) if rows else np.zeros(0, np.int64)
    c = np.concatenate(cols).astype(np.int64) if cols else np.zeros(0, np.int64)
    if r.size == 0:
        return 0, n_gt, n_tr
    m = coo_matrix((np.ones(r.size), (r, c)), shape=(G, T)).tocsr()   # duplicates summed
    m.eliminate_zeros()
    # bipartite graph: label ids 0..G-1, track ids G..G+T-1
    pr, pc = m.nonzero()
    graph = coo_matrix((np.ones(pr.size), (pr, pc + G)), shape=(G + T, G + T))
    _, label = connected_components(graph, directed=False)
    comp = label[pr]                                  # each pair's component
    order = np.argsort(comp, kind="stable")
    pr, pc, comp = pr[order], pc[order], comp[order]
    w = np.asarray(m[pr, pc]).ravel()
    starts = np.flatnonzero(np.r_[True, comp[1:] != comp[:-1], True])
    idtp = 0.0
    for a, b in zip(starts[:-1], starts[1:], strict=False):
        if b - a == 1:                                # one pair: it is the matching
            idtp += w[a]
            continue
        gi, gr = np.unique(pr[a:b], return_inverse=True)
        ti, tr = np.unique(pc[a:b], return_inverse=True)
        block = np.zeros((gi.size, ti.size))
        block[gr, tr] = w[a:b]
        ri, ci = linear_sum_assignment(block, maximize=True)
        idtp += block[ri, ci].sum()
    idtp_i = int(round(idtp))
    return idtp_i, n_gt - idtp_i, n_tr - idtp_i


def identity_metric(config: dict):
    """A trackeval.metrics.Identity whose eval_sequence is identity_counts (same fields, same
    combine_sequences)."""
    from trackeval.metrics import Identity  # optional: trackeval (the testbed extra)

    class ExactIdentity(Identity):
        def eval_sequence(self, data):
            res = {f: 0 for f in self.fields}
            if data["num_tracker_dets"] == 0:
                res["IDFN"] = data["num_gt_dets"]
                return res
            if data["num_gt_dets"] == 0:
                res["IDFP"] = data["num_tracker_dets"]
                return res
            counts = identity_counts(data, self.threshold)
            res["IDTP"], res["IDFN"], res["IDFP"] = (np.int64(v) for v in counts)   # as TrackEval
            return self._compute_final_fields(res)

    ExactIdentity.__name__ = "Identity"
    ExactIdentity.__qualname__ = "Identity"
    return ExactIdentity(config)
