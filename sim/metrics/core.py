"""evaluate(): one run's metrics.json content; combine(): several sequences the TrackEval way.

metrics.json layout (keys of issue 4, plus extras)::

    {"summary": {...}, "by_range": {"0-30": {...}, "30-50": {...}, "50-inf": {...}},
     "similarity": "center" | "iou", "tracker": str, "seed": int, "n_frames": int,
     "raw": {"all" | bin: {"trackeval": {...}, "testbed": {...}}}}

Every group holds the same keys: the standard ones from TrackEval (HOTA, DetA, AssA, MOTA,
MOTP, IDSW, IDF1, MT, ML, FP, FN, ...) and the testbed ones (drift_mean_m, drift_max_m,
reid_rate, ghost_tracks_confirmed, ghost_frames_reported, confirm_latency_frames, ...).
Rates are fractions in [0, 1] here, in memory (MOTA may be negative); what is written and
printed (metrics.json, the run line, study records) has them in percent, converted once by
sim.metrics.units.for_output. Counts are ints, undefined values are null. "raw" keeps the
summed counts so that ``combine`` can add sequences first and derive the scores after, as
TrackEval does.

Metrics the tracker's fields cannot give (``provided``, sim.metrics.needs) are null in the
summary and every bin, their raw counts null too, and ``"unavailable": {metric: reason}`` says
why; the key is there only when some metric is unavailable (a tracker that provides every
field writes the same metrics.json as before the key existed).
"""
from __future__ import annotations

import math

import numpy as np

from robmot.types import Tracks
from sim.base.frames import TruthFrame
from sim.metrics import standard as st
from sim.metrics import testbed
from sim.metrics import trackeval_adapter as te
from sim.metrics.needs import RAW_KEYS, STANDARD_KEYS, check_provided, unavailable
from sim.metrics.similarity import CENTER_SCALE_M, SIMILARITIES
from sim.metrics.tables import RANGE_BINS, EvalTables, build_tables

GROUPS = ("all",) + RANGE_BINS
SUMMARY_KEYS = ("HOTA", "DetA", "AssA", "MOTA", "MOTP", "IDSW", "IDF1", "MT", "ML", "FP", "FN",
                "drift_mean_m", "drift_max_m", "reid_rate", "ghost_tracks_confirmed",
                "ghost_frames_reported", "confirm_latency_frames")


def evaluate(truth, sensor, tracks, *, similarity: str = "center", tracker_name: str,
             seed: int, provided=None, missing_why=None) -> dict:
    """Score one run: truth[i], sensor[i] (or sensor=None), tracks[i] are frame i.

    With ``sensor=None`` every truth box is evaluated and the testbed metrics, which need the
    detections' provenance, are null. ``provided``: the robmot.types.Tracks field names the
    tracker filled (a frozenset; None = all); a metric that needs another field
    (sim.metrics.needs.NEEDS) is null, with its reason under ``"unavailable"``.
    ``missing_why``: {field: why it is missing}, for those reasons."""
    if similarity not in SIMILARITIES:
        raise ValueError(f"evaluate: similarity expected one of {list(SIMILARITIES)}, "
                         f"got {similarity!r}")
    provided = check_provided(provided)
    tb = build_tables(truth, sensor, tracks, similarity)
    gone = unavailable(provided, similarity, tb.has_sensor, missing_why)
    # scores are always derived from summed counts by combine_sequences, even for one sequence:
    # TrackEval's eval_sequence shortcuts (no truth, no tracks) leave some scores at 0 that
    # combine_sequences would derive differently (CLEAR: MOTA 0 vs -FP)
    standard = not any(k in gone for k in STANDARD_KEYS)
    raw_te = {g: standard_raw(tb, g) if standard else None for g in GROUPS}
    raw_tb = testbed.raw_counts(tb) if tb.has_sensor else dict.fromkeys(GROUPS)
    raw = {g: {"trackeval": raw_te[g], "testbed": _null_unavailable(raw_tb[g], gone)}
           for g in GROUPS}
    return _assemble(raw, similarity, tracker_name, seed, tb.n_frames, gone)


def _null_unavailable(counts: dict | None, gone: dict) -> dict | None:
    """Raw testbed counts with every count that only unavailable metrics read set to None."""
    if counts is None or not gone:
        return counts
    readers: dict[str, list[str]] = {}
    for metric, keys in RAW_KEYS.items():
        for k in keys:
            readers.setdefault(k, []).append(metric)
    return {k: None if k in readers and all(m in gone for m in readers[k]) else v
            for k, v in counts.items()}


def combine(results: list[dict], *, tracker_name: str | None = None) -> dict:
    """Several sequences' metrics.json dicts -> one, counts summed before scores are derived.

    Seeds that differ are kept as a list."""
    if not results:
        raise ValueError("combine: need at least one result")
    sims = {r["similarity"] for r in results}
    if len(sims) != 1:
        raise ValueError(f"combine: results use different similarities {sorted(sims)}")
    gone: dict[str, str] = {}
    for r in results:                  # unavailable in one sequence: unavailable in the sum
        for k, why in (r.get("unavailable") or {}).items():
            gone.setdefault(k, why)
    raw = {}
    for g in GROUPS:
        tes = [r["raw"][g]["trackeval"] for r in results]
        tev = None if any(t is None for t in tes) else te.to_jsonable(
            st.combine_raw([te.from_jsonable(t) for t in tes]))
        tbs = [r["raw"][g]["testbed"] for r in results]
        raw[g] = {"trackeval": tev,
                  "testbed": None if any(t is None for t in tbs) else testbed.combine_counts(tbs)}
    seeds = [r["seed"] for r in results]
    names = {r["tracker"] for r in results}
    name = tracker_name or (names.pop() if len(names) == 1 else "+".join(sorted(names)))
    return _assemble(raw, sims.pop(), name, seeds[0] if len(set(seeds)) == 1 else seeds,
                     sum(r.get("n_frames", 0) for r in results), gone)


def standard_raw(tb: EvalTables, group: str) -> dict:
    """TrackEval's raw HOTA, CLEAR and Identity results (metrics.json's "raw" layout) of all
    evaluated boxes or of one range bin, computed by the compiled kernels
    (sim.metrics.standard)."""
    return te.to_jsonable(st.combine_raw([st.eval_sequence(_group_sequence(tb, group))]))


def trackeval_raw(tb: EvalTables, group: str) -> dict:
    """standard_raw computed by TrackEval's own classes: the cross-check of the kernels
    (tests/sim/metrics/test_metrics_compiled.py), equal to standard_raw bit for bit."""
    return te.to_jsonable(te.combine_raw([te.eval_sequence(_group_data(tb, group))]))


def _group_rows(tb: EvalTables, group: str) -> tuple[np.ndarray, np.ndarray]:
    """Masks of the truth rows and track rows a group evaluates."""
    if group == "all":
        return tb.g_eval, tb.k_keep
    b = RANGE_BINS.index(group)
    return tb.g_eval & (tb.g_bin == b), tb.k_keep & (tb.k_bin == b)


def _group_sequence(tb: EvalTables, group: str) -> st.Sequence:
    """The group's sequence in flat form. A range bin skips the frames where it has no box (an
    empty frame changes no TrackEval count but CLR_Frames, which counts the bin's frames)."""
    g_in, k_in = _group_rows(tb, group)
    g_rows, k_rows = np.nonzero(g_in)[0], np.nonzero(k_in)[0]
    g_frame, k_frame, n = tb.g_frame[g_rows], tb.k_frame[k_rows], tb.n_frames
    if group != "all":
        present = np.unique(np.concatenate([g_frame, k_frame]))
        g_frame, k_frame = np.searchsorted(present, g_frame), np.searchsorted(present, k_frame)
        n = present.size
    on = g_in[tb.pair_g] & k_in[tb.pair_k]
    g_pos, k_pos = np.cumsum(g_in) - 1, np.cumsum(k_in) - 1        # row -> group row
    return st.sequence(n, g_frame, tb.g_id[g_rows], k_frame, tb.k_id[k_rows],
                       g_pos[tb.pair_g[on]], k_pos[tb.pair_k[on]], tb.pair_v[on])


def _group_data(tb: EvalTables, group: str) -> dict:
    """TrackEval's sequence dict for all evaluated boxes, or for one range bin."""
    sims_all = tb.frame_similarities()
    g_rows = np.nonzero(tb.g_eval)[0]
    k_rows = np.nonzero(tb.k_keep)[0]
    g_cut = np.searchsorted(tb.g_frame[g_rows], np.arange(1, tb.n_frames))
    k_cut = np.searchsorted(tb.k_frame[k_rows], np.arange(1, tb.n_frames))
    gt_ids = np.split(tb.g_id[g_rows], g_cut)
    tr_ids = np.split(tb.k_id[k_rows], k_cut)
    if group == "all":
        return te.sequence_data(gt_ids, tr_ids, sims_all)
    b = RANGE_BINS.index(group)
    g_in = np.split(tb.g_bin[g_rows] == b, g_cut)
    k_in = np.split(tb.k_bin[k_rows] == b, k_cut)
    keep_g, keep_k, sims = [], [], []
    for t in range(tb.n_frames):
        gm, km = g_in[t], k_in[t]
        if not (gm.any() or km.any()):
            continue            # an empty frame changes no TrackEval count: skip it
        keep_g.append(gt_ids[t][gm])
        keep_k.append(tr_ids[t][km])
        sims.append(sims_all[t][np.ix_(gm, km)])
    return te.sequence_data(keep_g, keep_k, sims)


def _standard(raw_te: dict | None, similarity: str) -> dict:
    if raw_te is None:                    # unavailable: the tracker lacks a field they need
        return dict.fromkeys(STANDARD_KEYS)
    s = te.summary(te.from_jsonable(raw_te))
    n_gt, n_tp = s["TP"] + s["FN"], s["TP"]
    if n_gt == 0:                         # ratios over the truth count are undefined
        for k in ("MOTA", "DetRe", "IDR"):
            s[k] = None
        if s["FP"] == 0:                  # nothing at all to evaluate in this group
            for k in ("HOTA", "DetA", "AssA", "DetPr", "IDF1", "IDP"):
                s[k] = None
    if n_tp == 0:
        s["MOTP"] = s["LocA"] = None
    # MOTP in metres: for "center", similarity = 1 - d / 4 m is linear in d
    s["MOTP_m"] = (CENTER_SCALE_M * (1.0 - s["MOTP"])
                   if similarity == "center" and s["MOTP"] is not None else None)
    return s


def _group_summary(raw_g: dict, similarity: str, gone: dict) -> dict:
    s = _standard(raw_g["trackeval"], similarity) | testbed.summary(raw_g["testbed"])
    s |= dict.fromkeys(k for k in gone if k in s)
    ordered = {k: s.pop(k) for k in SUMMARY_KEYS}
    return _clean(ordered | s)


def _assemble(raw, similarity, tracker_name, seed, n_frames, gone=None) -> dict:
    gone = gone or {}
    out = {
        "summary": _group_summary(raw["all"], similarity, gone),
        "by_range": {g: _group_summary(raw[g], similarity, gone) for g in RANGE_BINS},
        "similarity": similarity,
        "tracker": tracker_name,
        "seed": seed,
        "n_frames": int(n_frames),
        "raw": _clean(raw),
    }
    if gone:
        out["unavailable"] = dict(sorted(gone.items()))
    return out


def _clean(obj):
    """Python scalars only, NaN/inf -> None, so json.dumps(allow_nan=False) succeeds."""
    if isinstance(obj, dict):
        return {k: _clean(v) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return [_clean(v) for v in obj]
    if isinstance(obj, (bool, np.bool_)):
        return bool(obj)
    if isinstance(obj, (int, np.integer)):
        return int(obj)
    if isinstance(obj, (float, np.floating)):
        return float(obj) if math.isfinite(obj) else None
    return obj


def compile_kernels() -> None:
    """Compile (or load from numba's cache) every kernel evaluate uses, on a two-frame run:
    sim/warmup.py calls it, so that a first run does not wait for the compiler."""
    def frame(t):
        one = dict(ids=np.array([3]), xyz=np.zeros((1, 3)), lwh=np.ones((1, 3)), yaw=np.zeros(1))
        return (TruthFrame(frame=t, t=0.1 * t, velocity=np.zeros((1, 2)),
                           kind=np.zeros(1, np.int8), ego_pose=np.eye(4), **one),
                Tracks(xyz_pred=np.zeros((1, 3)), velocity=np.zeros((1, 2)),
                       P_diag=np.ones((1, 6)), confirmed=np.ones(1, bool), certainty=np.ones(1),
                       matched=np.zeros(1, bool), det_index=np.full(1, -1), score=np.ones(1),
                       reported=np.ones(1, bool), frame=t, **one))

    truth, tracks = zip(*(frame(t) for t in range(2)), strict=False)
    evaluate(list(truth), None, list(tracks), tracker_name="warm-up", seed=0)
