"""Metrics against known truth: TrackEval's HOTA/CLEAR/Identity on a BEV similarity, and the
testbed-only metrics (drift, re-identification, ghosts, confirmation latency), per range bin.

    from sim.metrics import evaluate, combine
    m = evaluate(truth, sensor, tracks, similarity="center", tracker_name="robmot", seed=0)
    json.dump(m, f, allow_nan=False)          # the run's metrics.json
    total = combine([m_seq0, m_seq1])         # counts summed first, scores derived after
    evaluate(..., provided=frozenset({"ids", "xyz", "lwh", "yaw", "reported"}))
    # a tracker with only those Tracks fields: what needs others is null, "unavailable" says why

Which fields each metric needs: sim.metrics.needs.NEEDS.

HOTA, CLEAR and Identity are TrackEval's, computed by compiled kernels equal to it bit for bit
(sim.metrics.standard); TrackEval itself is imported only by their cross-check
(sim.metrics.core.trackeval_raw) and by robmot eval's KITTI scoring (sim.kitti.evaluate).
"""
from sim.metrics.core import GROUPS, SUMMARY_KEYS, combine, evaluate
from sim.metrics.tables import RANGE_BINS, RANGE_EDGES_M

__all__ = ["evaluate", "combine", "SUMMARY_KEYS", "GROUPS", "RANGE_BINS", "RANGE_EDGES_M"]
