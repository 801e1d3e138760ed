"""HOTA, CLEAR and Identity compiled: TrackEval 1.3.0's results, bit for bit, at the speed of the
tracker.

    seq = sequence(n_frames, g_frame, g_id, k_frame, k_id, pair_g, pair_k, pair_v)
    raw = combine_raw([eval_sequence(seq)])    # what TrackEval's classes give, same types

``eval_sequence`` returns the dicts of ``HOTA/CLEAR/Identity.eval_sequence`` (Identity as
sim.metrics.identity computes it) from the kernels of sim.metrics.kernels; ``combine_raw`` and
the ``_*_final`` functions are TrackEval's ``combine_sequences`` and ``_compute_final_fields``,
copied statement for statement (same numpy operations on the same types, so the same bits).
TrackEval itself (sim.metrics.trackeval_adapter) stays the cross-check:
tests/sim/metrics/test_metrics_compiled.py compares the two on every scenario and on random
streams, json for json. TrackEval's per-frame Python loops over 19 alphas cost about 6× the
tracker on a 300-frame run; these kernels cost a fraction of it (docs/benchmarks.md).

A sequence here is TrackEval's ``data`` dict in flat form: rows of label boxes and of track
boxes, frame-ordered, and the non-zero similarities between a frame's label and track boxes
(TrackEval's similarity matrices are zero elsewhere).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from sim.metrics import kernels

THRESHOLD = 0.5            # TrackEval's match threshold on similarity (2 m for "center")
METRIC_NAMES = ("HOTA", "CLEAR", "Identity")
ALPHAS = np.arange(0.05, 0.99, 0.05)      # HOTA's array_labels
_EPS = np.finfo("float").eps
_I = np.int64


@dataclass(frozen=True, eq=False)
class Sequence:
    """One sequence in flat form (sim.metrics.kernels describes the arrays)."""
    num_timesteps: int
    num_gt_ids: int
    num_tracker_ids: int
    g_off: np.ndarray
    g_id: np.ndarray
    k_off: np.ndarray
    k_id: np.ndarray
    p_off: np.ndarray
    p_i: np.ndarray
    p_j: np.ndarray
    p_v: np.ndarray
    p_pair: np.ndarray
    pair_g: np.ndarray
    pair_t: np.ndarray

    @property
    def num_gt_dets(self) -> int:
        return int(self.g_id.size)

    @property
    def num_tracker_dets(self) -> int:
        return int(self.k_id.size)

    def kernel_args(self) -> tuple:
        return (self.g_off, self.g_id, self.k_off, self.k_id, self.p_off, self.p_i, self.p_j,
                self.p_v)


def sequence(n_frames: int, g_frame, g_id, k_frame, k_id, pair_g, pair_k, pair_v) -> Sequence:
    """A sequence from label rows (frame, raw id) and track rows, both frame-ordered, and the
    non-zero similarities (label row, track row, value). Ids are relabelled 0..n-1 in sorted
    order, as TrackEval's datasets do; ValueError when an id appears twice in one frame."""
    g_frame, k_frame = np.asarray(g_frame, _I), np.asarray(k_frame, _I)
    g_rel, n_g = _relabel(g_frame, np.asarray(g_id, _I))
    k_rel, n_k = _relabel(k_frame, np.asarray(k_id, _I))
    frames = np.arange(n_frames + 1)
    g_off = np.searchsorted(g_frame, frames).astype(_I)
    k_off = np.searchsorted(k_frame, frames).astype(_I)
    pair_g, pair_k = np.asarray(pair_g, _I), np.asarray(pair_k, _I)
    pair_v = np.asarray(pair_v, float)
    p_frame = g_frame[pair_g]
    if (p_frame[1:] < p_frame[:-1]).any():           # by frame (the order within one is free)
        order = np.argsort(p_frame, kind="stable")
        pair_g, pair_k, pair_v, p_frame = pair_g[order], pair_k[order], pair_v[order], \
            p_frame[order]
    if (k_frame[pair_k] != p_frame).any():
        raise ValueError("sequence: a similarity pairs boxes of different frames")
    p_off = np.searchsorted(p_frame, frames).astype(_I)
    key = g_rel[pair_g] * max(n_k, 1) + k_rel[pair_k]          # TrackEval's flat G x T index
    flat, p_pair = np.unique(key, return_inverse=True)
    return Sequence(
        num_timesteps=int(n_frames), num_gt_ids=n_g, num_tracker_ids=n_k,
        g_off=g_off, g_id=g_rel, k_off=k_off, k_id=k_rel,
        p_off=p_off, p_i=pair_g - g_off[p_frame], p_j=pair_k - k_off[p_frame], p_v=pair_v,
        p_pair=p_pair.astype(_I), pair_g=flat // max(n_k, 1), pair_t=flat % max(n_k, 1))


def _relabel(frame: np.ndarray, ids: np.ndarray) -> tuple[np.ndarray, int]:
    """Ids mapped to 0..n-1 over the sequence (TrackEval indexes its counts by id)."""
    if ids.size == 0:
        return np.zeros(0, _I), 0
    uniq, inv = np.unique(ids, return_inverse=True)
    inv = inv.astype(_I)
    twice = kernels.first_repeat(frame, inv, uniq.size)
    if twice >= 0:
        raise ValueError(f"frame {int(frame[twice])}: an id appears twice in one frame "
                         "(TrackEval needs unique ids per frame)")
    return inv, int(uniq.size)


# ------------------------------------------------------------------ one sequence's results
def eval_sequence(seq: Sequence) -> dict:
    """{"HOTA": res, "CLEAR": res, "Identity": res}: TrackEval's eval_sequence results."""
    return {"HOTA": _hota(seq), "CLEAR": _clear(seq), "Identity": _identity(seq)}


_HOTA_FLOAT_ARRAYS = ("HOTA", "DetA", "AssA", "DetRe", "DetPr", "AssRe", "AssPr", "LocA", "OWTA")
_HOTA_INT_ARRAYS = ("HOTA_TP", "HOTA_FN", "HOTA_FP")
_HOTA_FLOATS = ("HOTA(0)", "LocA(0)", "HOTALocA(0)")


def _hota(seq: Sequence) -> dict:
    res: dict = {}
    for field in _HOTA_FLOAT_ARRAYS + _HOTA_INT_ARRAYS:
        res[field] = np.zeros((len(ALPHAS)), dtype=float)
    for field in _HOTA_FLOATS:
        res[field] = 0
    if seq.num_tracker_dets == 0:
        res["HOTA_FN"] = seq.num_gt_dets * np.ones((len(ALPHAS)), dtype=float)
        res["LocA"] = np.ones((len(ALPHAS)), dtype=float)
        res["LocA(0)"] = 1.0
        return res
    if seq.num_gt_dets == 0:
        res["HOTA_FP"] = seq.num_tracker_dets * np.ones((len(ALPHAS)), dtype=float)
        res["LocA"] = np.ones((len(ALPHAS)), dtype=float)
        res["LocA(0)"] = 1.0
        return res
    (res["HOTA_TP"], res["HOTA_FN"], res["HOTA_FP"], loca, res["AssA"], res["AssRe"],
     res["AssPr"]) = kernels.hota(*seq.kernel_args(), seq.p_pair, seq.pair_g, seq.pair_t,
                                  seq.num_gt_ids, seq.num_tracker_ids, ALPHAS - _EPS)
    res["LocA"] = np.maximum(1e-10, loca) / np.maximum(1e-10, res["HOTA_TP"])
    return _hota_final(res)


_CLEAR_INTS = ("CLR_TP", "CLR_FN", "CLR_FP", "IDSW", "MT", "PT", "ML", "Frag", "CLR_Frames")
_CLEAR_FLOATS = ("MOTA", "MOTP", "MODA", "CLR_Re", "CLR_Pr", "MTR", "PTR", "MLR", "sMOTA",
                 "CLR_F1", "FP_per_frame", "MOTAL", "MOTP_sum")


def _clear(seq: Sequence) -> dict:
    res: dict = {}
    for field in _CLEAR_FLOATS + _CLEAR_INTS:
        res[field] = 0
    if seq.num_tracker_dets == 0:
        res["CLR_FN"] = seq.num_gt_dets
        res["ML"] = seq.num_gt_ids
        res["MLR"] = 1.0
        return res
    if seq.num_gt_dets == 0:
        res["CLR_FP"] = seq.num_tracker_dets
        res["MLR"] = 1.0
        return res
    counts, motp_sum, any_match = kernels.clear(*seq.kernel_args(), seq.num_gt_ids, THRESHOLD)
    tp, fn, fp, idsw, mt, pt, ml, frag = (int(c) for c in counts)
    # TrackEval's types: Python ints for the counts it adds up frame by frame, numpy ints
    # for those numpy counts, a float for Frag (a sum over a float array)
    res["CLR_TP"], res["CLR_FN"], res["CLR_FP"] = tp, fn, fp
    res["IDSW"], res["MT"], res["PT"], res["ML"] = _I(idsw), _I(mt), _I(pt), _I(ml)
    res["Frag"] = np.float64(frag)
    if any_match:
        res["MOTP_sum"] = np.float64(motp_sum)
    res["MOTP"] = res["MOTP_sum"] / np.maximum(1.0, res["CLR_TP"])
    res["CLR_Frames"] = seq.num_timesteps
    return _clear_final(res)


_ID_INTS = ("IDTP", "IDFN", "IDFP")
_ID_FLOATS = ("IDF1", "IDR", "IDP")


def _identity(seq: Sequence) -> dict:
    res: dict = {}
    for field in _ID_FLOATS + _ID_INTS:
        res[field] = 0
    if seq.num_tracker_dets == 0:
        res["IDFN"] = seq.num_gt_dets
        return res
    if seq.num_gt_dets == 0:
        res["IDFP"] = seq.num_tracker_dets
        return res
    idtp = kernels.identity_tp(seq.g_off, seq.g_id, seq.k_off, seq.k_id, seq.p_off, seq.p_v,
                               seq.p_pair, seq.pair_g, seq.pair_t, seq.num_gt_ids,
                               seq.num_tracker_ids, THRESHOLD)
    res["IDTP"] = _I(idtp)
    res["IDFN"] = _I(seq.num_gt_dets - idtp)
    res["IDFP"] = _I(seq.num_tracker_dets - idtp)
    return _identity_final(res)


# ----------------------------------------- TrackEval's combine_sequences and final fields
def combine_raw(raws: list[dict]) -> dict:
    """TrackEval's combine_sequences of HOTA, CLEAR and Identity over sequences' results."""
    return {"HOTA": _hota_combine([r["HOTA"] for r in raws]),
            "CLEAR": _clear_combine([r["CLEAR"] for r in raws]),
            "Identity": _identity_combine([r["Identity"] for r in raws])}


def _combine_sum(all_res: list[dict], field: str):
    return sum([r[field] for r in all_res])


def _combine_weighted_av(all_res: list[dict], field: str, comb_res: dict, weight_field: str):
    return sum([r[field] * r[weight_field] for r in all_res]) / np.maximum(
        1.0, comb_res[weight_field])


def _hota_combine(all_res: list[dict]) -> dict:
    res: dict = {}
    for field in _HOTA_INT_ARRAYS:
        res[field] = _combine_sum(all_res, field)
    for field in ["AssRe", "AssPr", "AssA"]:
        res[field] = _combine_weighted_av(all_res, field, res, weight_field="HOTA_TP")
    loca_weighted_sum = sum([r["LocA"] * r["HOTA_TP"] for r in all_res])
    res["LocA"] = np.maximum(1e-10, loca_weighted_sum) / np.maximum(1e-10, res["HOTA_TP"])
    return _hota_final(res)


def _hota_final(res: dict) -> dict:
    res["DetRe"] = res["HOTA_TP"] / np.maximum(1, res["HOTA_TP"] + res["HOTA_FN"])
    res["DetPr"] = res["HOTA_TP"] / np.maximum(1, res["HOTA_TP"] + res["HOTA_FP"])
    res["DetA"] = res["HOTA_TP"] / np.maximum(1, res["HOTA_TP"] + res["HOTA_FN"] + res["HOTA_FP"])
    res["HOTA"] = np.sqrt(res["DetA"] * res["AssA"])
    res["OWTA"] = np.sqrt(res["DetRe"] * res["AssA"])
    res["HOTA(0)"] = res["HOTA"][0]
    res["LocA(0)"] = res["LocA"][0]
    res["HOTALocA(0)"] = res["HOTA(0)"] * res["LocA(0)"]
    return res


def _clear_combine(all_res: list[dict]) -> dict:
    res: dict = {}
    for field in _CLEAR_INTS + ("MOTP_sum",):
        res[field] = _combine_sum(all_res, field)
    return _clear_final(res)


def _clear_final(res: dict) -> dict:
    num_gt_ids = res["MT"] + res["ML"] + res["PT"]
    res["MTR"] = res["MT"] / np.maximum(1.0, num_gt_ids)
    res["MLR"] = res["ML"] / np.maximum(1.0, num_gt_ids)
    res["PTR"] = res["PT"] / np.maximum(1.0, num_gt_ids)
    res["CLR_Re"] = res["CLR_TP"] / np.maximum(1.0, res["CLR_TP"] + res["CLR_FN"])
    res["CLR_Pr"] = res["CLR_TP"] / np.maximum(1.0, res["CLR_TP"] + res["CLR_FP"])
    res["MODA"] = (res["CLR_TP"] - res["CLR_FP"]) / np.maximum(1.0, res["CLR_TP"] + res["CLR_FN"])
    res["MOTA"] = ((res["CLR_TP"] - res["CLR_FP"] - res["IDSW"])
                   / np.maximum(1.0, res["CLR_TP"] + res["CLR_FN"]))
    res["MOTP"] = res["MOTP_sum"] / np.maximum(1.0, res["CLR_TP"])
    res["sMOTA"] = ((res["MOTP_sum"] - res["CLR_FP"] - res["IDSW"])
                    / np.maximum(1.0, res["CLR_TP"] + res["CLR_FN"]))
    res["CLR_F1"] = res["CLR_TP"] / np.maximum(
        1.0, res["CLR_TP"] + 0.5 * res["CLR_FN"] + 0.5 * res["CLR_FP"])
    res["FP_per_frame"] = res["CLR_FP"] / np.maximum(1.0, res["CLR_Frames"])
    safe_log_idsw = np.log10(res["IDSW"]) if res["IDSW"] > 0 else res["IDSW"]
    res["MOTAL"] = ((res["CLR_TP"] - res["CLR_FP"] - safe_log_idsw)
                    / np.maximum(1.0, res["CLR_TP"] + res["CLR_FN"]))
    return res


def _identity_combine(all_res: list[dict]) -> dict:
    res: dict = {}
    for field in _ID_INTS:
        res[field] = _combine_sum(all_res, field)
    return _identity_final(res)


def _identity_final(res: dict) -> dict:
    res["IDR"] = res["IDTP"] / np.maximum(1.0, res["IDTP"] + res["IDFN"])
    res["IDP"] = res["IDTP"] / np.maximum(1.0, res["IDTP"] + res["IDFP"])
    res["IDF1"] = res["IDTP"] / np.maximum(
        1.0, res["IDTP"] + 0.5 * res["IDFP"] + 0.5 * res["IDFN"]
    )
    return res
