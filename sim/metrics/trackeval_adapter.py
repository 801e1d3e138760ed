"""Feed TrackEval's HOTA, CLEAR and Identity classes, and read their results back.

A run's metrics are computed by the compiled kernels of sim.metrics.standard, equal to
TrackEval's to the bit; TrackEval's own classes, fed here, are their cross-check (tests, and
sim.metrics.core.trackeval_raw), and what ``robmot eval`` scores KITTI with (sim.kitti.evaluate).
We build the per-sequence ``data`` dict that TrackEval's ``Metric.eval_sequence`` expects
(ids relabelled to 0..n-1 per sequence, one similarity matrix per frame) and call
``combine_sequences`` to merge sequences, which sums the counts first and derives the scores
from the sums.

TrackEval 1.3.0 under numpy 2.4: the three metric classes run unchanged (no ``np.float``
aliases in their code paths). Two things the adapter takes care of:
- CLEAR and Identity print their config on construction unless ``PRINT_CONFIG`` is False;
- raw results hold numpy arrays and numpy scalars, so ``to_jsonable`` / ``from_jsonable``
  convert them for metrics.json (and back for ``combine``).
"""
from __future__ import annotations

import numpy as np

from sim.metrics.identity import identity_metric
from sim.metrics.standard import METRIC_NAMES, THRESHOLD


def _metric_objects() -> dict:
    # optional: trackeval (the testbed extra)
    from trackeval.metrics import CLEAR, HOTA  # heavy import, only when scoring


    cfg = {"THRESHOLD": THRESHOLD, "PRINT_CONFIG": False}
    return {"HOTA": HOTA(), "CLEAR": CLEAR(dict(cfg)), "Identity": identity_metric(dict(cfg))}


def sequence_data(gt_ids: list[np.ndarray], tr_ids: list[np.ndarray],
                  sims: list[np.ndarray]) -> dict:
    """TrackEval's per-sequence dict from per-frame raw ids and (G_t, T_t) similarities."""
    n_t = len(gt_ids)
    gt_rel, n_gt = _relabel(gt_ids)
    tr_rel, n_tr = _relabel(tr_ids)
    return {
        "num_timesteps": n_t,
        "num_gt_ids": n_gt,
        "num_tracker_ids": n_tr,
        "gt_ids": gt_rel,
        "tracker_ids": tr_rel,
        "similarity_scores": sims,
        "num_gt_dets": int(sum(len(g) for g in gt_ids)),
        "num_tracker_dets": int(sum(len(t) for t in tr_ids)),
    }


def _relabel(ids_per_frame: list[np.ndarray]) -> tuple[list[np.ndarray], int]:
    """Map ids to 0..n-1 over the sequence (TrackEval indexes count arrays by id)."""
    lens = np.array([len(a) for a in ids_per_frame], np.int64)
    if lens.sum() == 0:
        return [np.zeros(0, np.int64) for _ in ids_per_frame], 0
    flat = np.concatenate([np.asarray(a, dtype=np.int64) for a in ids_per_frame])
    uniq, inv = np.unique(flat, return_inverse=True)
    frame = np.repeat(np.arange(lens.size), lens)
    per_frame = np.unique(frame * uniq.size + inv)
    if per_frame.size != flat.size:
        key = frame * uniq.size + inv
        _, first, cnt = np.unique(key, return_index=True, return_counts=True)
        t = int(frame[first[cnt > 1][0]])
        raise ValueError(f"frame {t}: an id appears twice in one frame (TrackEval needs "
                         "unique ids per frame)")
    return np.split(inv.astype(np.int64), np.cumsum(lens)[:-1]), int(uniq.size)


def eval_sequence(data: dict) -> dict:
    """Raw TrackEval results of one sequence: {"HOTA": res, "CLEAR": res, "Identity": res}."""
    return {name: m.eval_sequence(data) for name, m in _metric_objects().items()}


def combine_raw(raws: list[dict]) -> dict:
    """TrackEval's combine_sequences over several sequences' raw results."""
    objs = _metric_objects()
    return {name: objs[name].combine_sequences({str(i): r[name] for i, r in enumerate(raws)})
            for name in METRIC_NAMES}


def summary(raw: dict) -> dict:
    """The standard metrics.json fields from raw results (HOTA family averaged over alphas,
    as TrackEval's own summary does)."""
    h, c, i = raw["HOTA"], raw["CLEAR"], raw["Identity"]
    return {
        "HOTA": float(np.mean(h["HOTA"])), "DetA": float(np.mean(h["DetA"])),
        "AssA": float(np.mean(h["AssA"])), "DetRe": float(np.mean(h["DetRe"])),
        "DetPr": float(np.mean(h["DetPr"])), "LocA": float(np.mean(h["LocA"])),
        "MOTA": float(c["MOTA"]), "MOTP": float(c["MOTP"]), "IDSW": int(c["IDSW"]),
        "IDF1": float(i["IDF1"]), "IDP": float(i["IDP"]), "IDR": float(i["IDR"]),
        "MT": int(c["MT"]), "PT": int(c["PT"]), "ML": int(c["ML"]),
        "FP": int(c["CLR_FP"]), "FN": int(c["CLR_FN"]), "TP": int(c["CLR_TP"]),
        "Frag": int(c["Frag"]),
    }


def to_jsonable(raw: dict) -> dict:
    """Raw results with numpy arrays/scalars turned into lists/floats/ints."""
    return {name: {k: _py(v) for k, v in res.items()} for name, res in raw.items()}


def from_jsonable(raw: dict) -> dict:
    return {name: {k: np.asarray(v, dtype=float) if isinstance(v, list) else v
                   for k, v in res.items()} for name, res in raw.items()}


def _py(v):
    if isinstance(v, np.ndarray):
        return [float(x) for x in v]
    if isinstance(v, (np.integer, int)):
        return int(v)
    return float(v)
