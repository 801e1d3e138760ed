"""Why a replayed detector gives the online tracker a lower AssA than the real one: the
measurements behind docs/sim_to_real_gap.md.

    python -m sim.experiments.assa_gap --detectors casa pointrcnn --split fit val --seeds 5
    python -m sim.experiments.assa_gap --detectors casa --split fit val --seeds 5 --fit-coupling
    (python -m sim.eval.assa_gap, its older name, runs the same)

For one detections folder (a real detector's, or a replay written by
`sim.experiments.sim_to_real.replay_folder`) and the KITTI labels of the same sequences, `life`
(sim.fit.life) matches every labelled vehicle box to a detection per frame exactly as `robmot
fit-profile` / `robmot calibrate` do (Hungarian, BEV centre <= 2 m;
`sim.fit.observations.collect`) and steps
the RobMOT tracker (the detector's appendix preset, variant `robmot`) over the same boxes
frame by frame, so each label box knows what became of its detection: missed, dropped by the
observational gate, held by an unconfirmed track, or reported (confirmed and matched: what the
online tracker outputs). `summarise` turns that into the statistics compared in the report
(Car labels only):

- outcome shares of the label boxes (missed / gated out / unconfirmed / reported);
- fragmentation: tracks per label track, re-births and their cause (the label's previous
  track was deleted by the cache, or still lived — confirmed or not — and the detection fell
  outside its gate σ or lost the assignment), reported-id switches, confirmation latency,
  tracks that never confirm;
- misses: P(miss | detected the frame before), P(miss | missed the frame before), the run
  lengths of consecutive misses inside a label track, and the runs of frames the tracker does
  not see (missed or gated out);
- true-positive scores: shares below the gate, next to a miss and elsewhere, and the lag-1/5/10
  autocorrelation of each label track's normal scores (rank within the range bin, so range
  does not make it);
- position error: marginal variance of detection − label (x, y) against the variance of its
  frame-to-frame difference (what the Kalman filter and the gate see), i.e. its lag-1
  correlation; 2D IoU with the label's box and the error medians per channel, by range;
- a BEV proxy of AssA (the HOTA association score with this matching: per reported label box
  |TPA| / (|TPA| + |FNA| + |FPA|), averaged), per IoU threshold, and `swapped_iou`: the proxy
  with one arm's tracking and the other arm's box quality (the label boxes are the same).

`compare` adds `robmot track` + `robmot eval` (TrackEval) of both arms with HOTA's AssA / DetA
per IoU threshold. `fit_score_coupling` fits the prototype profile field
`detection.score_coupling` on a profile's own fit sequences (simulated moments; the tracker is
not involved).
"""
from __future__ import annotations

import argparse
import gzip
import json
import math
import shutil
import sys
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.stats import norm, rankdata

import sim.kitti.evaluate as kitti
from sim.base.paths import REPO_ROOT
from sim.experiments.sim_to_real import _has, replay_folder
from sim.fit.life import REBIRTH_CAUSES, Life, head_starts, life, tracker_config, tracks_of
from sim.fit.observations import sequence_file
from sim.io import vendored
from sim.kitti.splits import label_sequences, resolve_split
from sim.kitti.track import Writing, track_folder
from sim.metrics.units import UNITS, current, in_percent, to_percent
from sim.sensor.fitted import read_profile, write_profile

OUTCOMES = ("missed", "gated", "unconfirmed", "reported")
MISS_RUN_BINS = ((1, 1), (2, 2), (3, 4), (5, 10), (11, 10 ** 9))
LAGS = (1, 5, 10)
SCORE_RANGE_EDGES = (0.0, 20.0, 40.0, 60.0)   # rank scores within these range bins [m]
IOU_LEVELS = (0.5, 0.7, 0.8, 0.9)
PROXY_ALPHAS = (0.5, 0.7, 0.8, 0.9)
REPORT_RANGE_BINS = ((0.0, 20.0), (20.0, 40.0), (40.0, 60.0), (60.0, math.inf))


# ----------------------------------------------------------------------------------------
# statistics

def normal_scores(score, r, edges=SCORE_RANGE_EDGES) -> np.ndarray:
    """Φ⁻¹ of each score's rank within its range bin (nan stays nan)."""
    z = np.full(score.shape, np.nan)
    b = np.searchsorted(np.asarray(edges), r, side="right") - 1
    for k in range(len(edges)):
        m = (b == k) & np.isfinite(score)
        if m.sum() > 1:
            z[m] = norm.ppf(rankdata(score[m]) / (m.sum() + 1))
    return z


def lag_corr(tracks, values, frame, lag: int) -> float | None:
    """Pearson correlation of values[t], values[t + lag] within each track (both finite)."""
    a, b = [], []
    for rows in tracks:
        v = values[rows]
        f = frame[rows]
        pos = {int(x): i for i, x in enumerate(f)}
        for i, x in enumerate(f):
            j = pos.get(int(x) + lag)
            if j is not None and np.isfinite(v[i]) and np.isfinite(v[j]):
                a.append(v[i])
                b.append(v[j])
    if len(a) < 3 or np.std(a) == 0 or np.std(b) == 0:
        return None
    return float(np.corrcoef(a, b)[0, 1])


def summarise(lf: Life, config) -> dict:
    """The report's statistics of one Life (Car labels)."""
    car = lf.car
    hit = lf.det >= 0
    gated = hit & (lf.track < 0)
    out: dict = {"label_boxes": int(car.sum())}
    outcome = np.where(~hit, 0, np.where(gated, 1, np.where(~lf.reported, 2, 3)))
    out["outcome"] = {name: float(np.mean(outcome[car] == k)) for k, name in enumerate(OUTCOMES)}
    out["outcome_near"] = {name: float(np.mean(outcome[car & (lf.r < 40)] == k))
                           for k, name in enumerate(OUTCOMES)}
    tracks = tracks_of(lf, car)
    out["label_tracks"] = len(tracks)
    # fragmentation
    n_ids, n_rep_ids, switches, rebirths = [], [], 0, np.zeros(len(REBIRTH_CAUSES), int)
    never = 0
    for rows in tracks:
        tid = lf.track[rows]
        held = tid[tid >= 0]
        n_ids.append(np.unique(held).size)
        rep = tid[lf.reported[rows]]
        n_rep_ids.append(np.unique(rep).size)
        switches += int(np.sum(rep[1:] != rep[:-1]))
        c = lf.cause[rows]
        for k in c[c >= 0]:
            rebirths[k] += 1
        if held.size and not lf.reported[rows].any():
            never += 1
    n_ids, n_rep_ids = np.asarray(n_ids), np.asarray(n_rep_ids)
    out["tracks_per_label_track"] = float(n_ids.mean()) if n_ids.size else None
    out["reported_ids_per_label_track"] = float(n_rep_ids[n_rep_ids > 0].mean()) \
        if (n_rep_ids > 0).any() else None
    out["reported_id_switches"] = switches
    out["rebirths"] = int(rebirths.sum())
    out["rebirth_causes"] = {
        name: int(v) for name, v in zip(REBIRTH_CAUSES, rebirths, strict=False)
    }
    out["label_tracks_never_reported"] = never
    # the start of a label track: how soon it is first reported, and whether the track that
    # reports it was already there (born on detections before the label track begins)
    first_rep, head = [], []
    for rows in tracks:
        rep = np.flatnonzero(lf.reported[rows])
        first_rep.append(rep[0] if rep.size else len(rows))
        held = np.flatnonzero(lf.track[rows] >= 0)
        if held.size:
            head.append(int(lf.frame[rows[0]] - lf.track_birth[rows[held[0]]]))
    first_rep, head = np.asarray(first_rep), np.asarray(head)
    out["frames_to_first_report_median"] = float(np.median(first_rep)) if first_rep.size else None
    out["first_report_within_4"] = float(np.mean(first_rep <= 4)) if first_rep.size else None
    out["unreported_before_first_report"] = float(first_rep.sum() / max(int(car.sum()), 1))
    out["first_track_born_before_label"] = float(np.mean(head > 0)) if head.size else None
    out["label_tracks_over_90pct_reported"] = int(sum(lf.reported[r].mean() > 0.9
                                                      for r in tracks))
    lat = lf.latency[car & (lf.latency >= 0)]
    out["confirm_latency_mean"] = float(lat.mean()) if lat.size else None
    out["confirmations"] = int(lat.size)
    # misses
    n11 = n10 = n01 = n00 = 0
    runs = []
    for rows in tracks:
        f = lf.frame[rows]
        h = hit[rows]
        consec = np.diff(f) == 1
        a, b = h[:-1][consec], h[1:][consec]
        n11 += int(np.sum(a & b))
        n10 += int(np.sum(a & ~b))
        n01 += int(np.sum(~a & b))
        n00 += int(np.sum(~a & ~b))
        # interior miss runs: between two detections of the label track
        det_at = np.flatnonzero(h)
        if det_at.size > 1:
            gaps = np.diff(f[det_at]) - 1
            runs += [int(g) for g in gaps if g > 0]
    out["miss_rate"] = float(1 - hit[car].mean())
    out["p_miss_after_hit"] = n10 / max(n11 + n10, 1)
    out["p_miss_after_miss"] = n00 / max(n01 + n00, 1)
    runs = np.asarray(runs, int)
    out["interior_miss_runs"] = int(runs.size)
    out["interior_miss_runs_per_1000_boxes"] = 1000 * runs.size / max(int(car.sum()), 1)
    out["miss_run_share"] = [float(np.mean((runs >= a) & (runs <= b))) if runs.size else 0.0
                             for a, b in MISS_RUN_BINS]
    out["miss_run_mean"] = float(runs.mean()) if runs.size else 0.0
    # interruptions of what the tracker sees: a frame whose detection is missed or gated out
    seen = hit & ~gated
    u_runs, n_ss, n_su = [], 0, 0
    for rows in tracks:
        f, v = lf.frame[rows], seen[rows]
        c = np.diff(f) == 1
        n_ss += int(np.sum(v[:-1][c] & v[1:][c]))
        n_su += int(np.sum(v[:-1][c] & ~v[1:][c]))
        at = np.flatnonzero(v)
        if at.size > 1:
            g = np.diff(f[at]) - 1
            u_runs += [int(x) for x in g if x > 0]
    u_runs = np.asarray(u_runs, int)
    out["unseen_runs_per_1000_boxes"] = 1000 * u_runs.size / max(int(car.sum()), 1)
    out["unseen_run_mean"] = float(u_runs.mean()) if u_runs.size else 0.0
    out["p_unseen_after_seen"] = n_su / max(n_ss + n_su, 1)
    # scores of true positives
    s = lf.score[car & hit]
    floor = config.score_floor if config.validity_score == "paper" else 1.0
    out["tp_score_below_alpha_conf"] = float(np.mean(s <= config.alpha_conf))
    out["tp_score_below_alpha_nconf"] = float(np.mean(s < config.alpha_nconf))
    out["tp_score_below_1"] = float(np.mean(s < 1.0))
    out["tp_score_below_floor"] = float(np.mean(s <= floor))
    z = normal_scores(lf.score, lf.r)
    out["score_acf"] = {str(k): lag_corr(tracks, z, lf.frame, k) for k in LAGS}
    # score after a gap: the validity mechanism penalises a gap by d / s of the next score
    after_gap = []
    for rows in tracks:
        h = hit[rows]
        f = lf.frame[rows]
        det_at = np.flatnonzero(h)
        if det_at.size > 1:
            gap = np.diff(f[det_at]) > 1
            after_gap += list(lf.score[rows][det_at[1:][gap]])
    after_gap = np.asarray(after_gap)
    out["tp_score_after_gap_q50"] = float(np.median(after_gap)) if after_gap.size else None
    out["tp_score_after_gap_below_1"] = float(np.mean(after_gap < 1)) if after_gap.size else None
    near = near_miss(lf)
    out["score_near_miss"] = float(np.mean(z[near])) if near.any() else None
    out["tp_gated_near_miss"] = float(np.mean(lf.score[near] <= config.alpha_conf)) \
        if near.any() else None
    far = car & hit & ~near
    out["tp_gated_elsewhere"] = float(np.mean(lf.score[far] <= config.alpha_conf)) \
        if far.any() else None
    # position error, marginal and frame to frame
    e = lf.err[car & hit]
    de = []
    for rows in tracks:
        f = lf.frame[rows]
        er = lf.err[rows]
        ok = (np.diff(f) == 1) & np.isfinite(er[1:, 0]) & np.isfinite(er[:-1, 0])
        de.append((er[1:] - er[:-1])[ok])
    de = np.concatenate(de) if de else np.zeros((0, 2))
    out["err_var"] = [float(v) for v in np.var(e, axis=0)]
    out["err_diff_var"] = [float(v) for v in np.var(de, axis=0)]
    out["err_lag1_corr"] = [float(1 - dv / (2 * v)) if v > 0 else None
                            for v, dv in zip(out["err_var"], out["err_diff_var"], strict=False)]
    out["err_diff_rms"] = float(np.sqrt(np.mean(np.sum(de ** 2, axis=1)))) if de.size else None
    out["err_diff_over_1m"] = float(np.mean(np.hypot(*de.T) > 1.0)) if de.size else None
    # 2D box quality of true positives (what HOTA's IoU thresholds see) and its persistence
    iou = lf.iou[car & hit]
    out["iou_mean"] = float(np.mean(iou)) if iou.size else None
    out["iou_share_above"] = {str(a): float(np.mean(iou >= a)) for a in IOU_LEVELS}
    out["iou_acf"] = {str(k): lag_corr(tracks, normal_scores(lf.iou, lf.r), lf.frame, k)
                      for k in LAGS}
    # how much of the spread of P(IoU >= 0.7) is between label tracks (persistent quality)
    per = [np.nanmean(lf.iou[rows] >= 0.7) for rows in tracks
           if np.isfinite(lf.iou[rows]).sum() >= 10]
    p = float(np.mean(iou >= 0.7)) if iou.size else 0.0
    out["iou70_between_track_var_share"] = float(np.var(per) / (p * (1 - p))) \
        if per and 0 < p < 1 else None
    # box quality by range: what the error model's range dependence gives
    out["by_range"] = {}
    for lo, hi in REPORT_RANGE_BINS:
        m = car & hit & (lf.r >= lo) & (lf.r < hi)
        out["by_range"][f"{lo:g}"] = None if not m.any() else {
            "iou_mean": float(np.mean(lf.iou[m])), "iou_ge_0.9": float(np.mean(lf.iou[m] >= 0.9)),
            "med_abs_xy": [float(v) for v in np.median(np.abs(lf.err[m]), axis=0)],
            "med_abs_box": [float(v) for v in np.median(lf.err_box[m], axis=0)]}
    out["assa_proxy"] = assa_proxy(lf)
    pooled = pooled_iou(lf)
    out["assa_proxy_by_alpha"] = {f"{a:.1f}": assa_proxy(lf, a) for a in PROXY_ALPHAS}
    out["assa_proxy_pooled_iou"] = {f"{a:.1f}": assa_proxy(lf, a, pooled) for a in PROXY_ALPHAS}
    return out


def assa_proxy(lf: Life, alpha: float | None = None, iou=None) -> float | None:
    """HOTA's association score with this matching at one threshold: mean over reported Car
    label boxes (with 2D IoU >= alpha, when given) of |TPA| / (|TPA| + |FNA| + |FPA|) of their
    (label track, track) pair. `iou` replaces lf.iou (a counterfactual)."""
    car = lf.car
    iou = lf.iou if iou is None else iou
    gt_key = lf.seq * (1 << 32) + lf.label
    gt_n: dict = {}
    for k in gt_key[car]:
        gt_n[int(k)] = gt_n.get(int(k), 0) + 1
    ok = car & lf.reported
    if alpha is not None:
        ok &= iou >= alpha
    rep = np.flatnonzero(ok)
    if rep.size == 0:
        return None
    pair: dict = {}
    for i in rep:
        key = (int(gt_key[i]), int(lf.seq[i]), int(lf.track[i]))
        pair[key] = pair.get(key, 0) + 1
    total = 0.0
    for (g, s, t), tpa in pair.items():
        a = tpa / (gt_n[g] + lf.track_rows[(s, t)] - tpa)
        total += tpa * a
    return total / rep.size


def pooled_iou(lf: Life, seed: int = 0) -> np.ndarray:
    """lf.iou with the true positives' IoUs permuted across label tracks within each range bin
    (10 m) and KITTI sequence-independent: the marginal by range kept, each label track's own
    level of box quality (its between-track spread) removed."""
    rng = np.random.default_rng(seed)
    out = lf.iou.copy()
    b = np.floor(lf.r / 10.0).astype(np.int64)
    for k in np.unique(b):
        m = np.flatnonzero((b == k) & np.isfinite(out) & lf.car)
        out[m] = out[rng.permutation(m)]
    return out


def hota_scores(det_dir, detector: str, sequences, work, config=None, labels=None) -> dict:
    """`robmot track` (variant robmot, the detector's preset) and `robmot eval` of a detections
    folder, as sim.eval.sim_to_real scores it, with HOTA's AssA, DetA and LocA per IoU
    threshold α (TrackEval's 19 thresholds 0.05 .. 0.95) beside the summary."""


    cfg = config or tracker_config(detector)
    tracks = Path(work)
    if tracks.exists():
        shutil.rmtree(tracks)
    track_folder(det_dir, tracks, cfg, vendored.CALIB, None, Writing(), sequences=sequences)
    seen: list = []
    original = kitti._summary

    def keep(raw):
        seen.append(raw)
        return original(raw)

    kitti._summary = keep
    try:
        with kitti.KittiEvaluation(labels, ",".join(sequences), None) as ev, \
                warnings.catch_warnings():
            warnings.simplefilter("ignore")
            res = ev.evaluate(tracks, by_range=False)
    finally:
        kitti._summary = original
    h = seen[-1]["HOTA"]              # the combined sequences' raw result comes last
    out = {k: float(res.combined.summary[k]) for k in ("HOTA", "DetA", "AssA", "LocA", "AssRe",
                                                       "AssPr", "MOTA", "IDSW")}
    out["by_alpha"] = {k: [float(v) for v in h[k]] for k in ("HOTA", "DetA", "AssA", "AssRe",
                                                             "AssPr", "LocA")}
    return out


ALPHAS = tuple(np.arange(0.05, 0.99, 0.05))


# ----------------------------------------------------------------------------------------
# the comparison: real vs replayed, on the same sequences

def compare(detector: str, split: str = "fit", seed: int = 0, work="out/assa_gap",
            profile=None, profile_overrides=None) -> dict:
    """{'real': summary, 'sim': summary} on the profile's fit sequences (split="fit") or on
    the val sequences the detector has files for (split="val"), one replay seed."""
    path = Path(profile) if profile else REPO_ROOT / "data" / "profiles" / f"{detector}.yaml"
    prof = read_profile(path)
    if split == "fit":
        seqs = list(prof.source.get("sequences", []))
    else:
        seqs = resolve_split(split, list(label_sequences(vendored.LABELS)), str(vendored.LABELS))
    real_dir = vendored.detections(detector)
    seqs = [s for s in seqs if _has(real_dir, s)]
    cfg = tracker_config(detector)
    base = Path(work) / detector / f"{split}-seed{seed}"
    sim_dir = replay_folder(str(path), seqs, seed, base / "det")
    out = {"detector": detector, "split": split, "seed": seed, "sequences": seqs,
           "profile": path.name}
    lives = {}
    for arm, folder in (("real", real_dir), ("sim", sim_dir)):
        labels = sim_dir / "labels" if arm == "sim" else None    # the replay's own truth
        lives[arm] = life(folder, detector, seqs, labels=labels, config=cfg)
        out[arm] = summary_in_percent({
            **summarise(lives[arm], cfg),
            "tracker": hota_scores(folder, detector, seqs, base / f"tracks-{arm}", cfg,
                                   labels=labels)})
    out["swapped_iou"] = _proxies_in_percent(swapped_iou(lives["real"], lives["sim"]))
    return out


# the AssA proxies of a summary (and of swapped_iou): fractions from assa_proxy, percent in
# compare's results, as HOTA's AssA beside them
PROXIES = ("assa_proxy", "assa_proxy_by_alpha", "assa_proxy_pooled_iou")


def _proxies_in_percent(v):
    """An AssA proxy, or a mapping of them (at any depth), in percent (None stays None)."""
    if isinstance(v, dict):
        return {k: _proxies_in_percent(x) for k, x in v.items()}
    return to_percent(v)


def tracker_in_percent(scores: dict) -> dict:
    """hota_scores' result (fractions, as the evaluation gives them) in percent: the summary's
    rates and every `by_alpha` list (IDSW stays a count)."""
    return {**in_percent(scores),
            "by_alpha": {k: [to_percent(v) for v in vals]
                         for k, vals in scores["by_alpha"].items()}}


def summary_in_percent(s: dict) -> dict:
    """One arm's statistics (summarise + its `tracker` scores) with the tracker's scores and the
    AssA proxies in percent; the detector and track statistics (shares of boxes, miss rates,
    correlations) stay fractions, as the table prints them."""
    out = {**s, **{k: _proxies_in_percent(s[k]) for k in PROXIES if k in s}}
    if "tracker" in s:
        out["tracker"] = tracker_in_percent(s["tracker"])
    return out


def swapped_iou(real: Life, sim: Life) -> dict:
    """The AssA proxy per IoU threshold with one arm's tracking (which label boxes are
    reported, under which track) and the other arm's box quality (each label box's 2D IoU,
    where the other arm detected it): separates what the tracker made of the detections from
    how well the boxes sit."""
    if not (np.array_equal(real.seq, sim.seq) and np.array_equal(real.frame, sim.frame)
            and np.array_equal(real.label, sim.label)):
        raise ValueError("swapped_iou: the two arms hold different label boxes")

    def donor(own, other):
        return np.where(np.isfinite(other), other, own)

    return {"sim_tracking_real_iou": {f"{a:.1f}": assa_proxy(sim, a, donor(sim.iou, real.iou))
                                      for a in PROXY_ALPHAS},
            "real_tracking_sim_iou": {f"{a:.1f}": assa_proxy(real, a, donor(real.iou, sim.iou))
                                      for a in PROXY_ALPHAS}}


def _alpha(key, a):           # the rows read percent (compare's results)
    i = int(round(a / 0.05)) - 1
    return lambda s: s["tracker"]["by_alpha"][key][i]


ROWS = (
    *((f"robmot eval {k}", (lambda key: lambda s: s["tracker"][key])(k), "{:.2f}")
      for k in ("HOTA", "DetA", "AssA", "AssRe", "AssPr", "LocA")),
    *((f"AssA at α = {a:.2f}", _alpha("AssA", a), "{:.2f}")
      for a in (0.1, 0.3, 0.5, 0.7, 0.8, 0.9)),
    *((f"DetA at α = {a:.2f}", _alpha("DetA", a), "{:.2f}") for a in (0.1, 0.5, 0.8)),
    ("label boxes (Car)", lambda s: s["label_boxes"], "{:d}"),
    ("missed", lambda s: s["outcome"]["missed"], "{:.3f}"),
    ("gated out", lambda s: s["outcome"]["gated"], "{:.3f}"),
    ("held by an unconfirmed track", lambda s: s["outcome"]["unconfirmed"], "{:.3f}"),
    ("reported", lambda s: s["outcome"]["reported"], "{:.3f}"),
    ("reported, < 40 m", lambda s: s["outcome_near"]["reported"], "{:.3f}"),
    ("AssA proxy (BEV matching, any IoU)", lambda s: s["assa_proxy"], "{:.2f}"),
    *((f"AssA proxy, IoU >= {a}", (lambda q: lambda s: s["assa_proxy_by_alpha"][q])(a),
       "{:.2f}") for a in (f"{x:.1f}" for x in PROXY_ALPHAS)),
    *((f"… IoUs pooled across label tracks, IoU >= {a}",
       (lambda q: lambda s: s["assa_proxy_pooled_iou"][q])(a), "{:.2f}")
      for a in (f"{x:.1f}" for x in PROXY_ALPHAS)),
    ("label tracks", lambda s: s["label_tracks"], "{:d}"),
    ("tracks per label track", lambda s: s["tracks_per_label_track"], "{:.2f}"),
    ("reported ids per reported label track", lambda s: s["reported_ids_per_label_track"],
     "{:.2f}"),
    ("reported-id switches", lambda s: s["reported_id_switches"], "{:d}"),
    ("label tracks never reported", lambda s: s["label_tracks_never_reported"], "{:d}"),
    ("re-births", lambda s: s["rebirths"], "{:d}"),
    *((f"… {c.replace('_', ' ')}", (lambda x: lambda s: s["rebirth_causes"][x])(c), "{:d}")
      for c in REBIRTH_CAUSES),
    ("label tracks more than 90 % reported", lambda s: s["label_tracks_over_90pct_reported"],
     "{:d}"),
    ("frames from a label track's start to its first report: median",
     lambda s: s["frames_to_first_report_median"], "{:.1f}"),
    ("… share within 4 frames", lambda s: s["first_report_within_4"], "{:.3f}"),
    ("label boxes before their track's first report (share)",
     lambda s: s["unreported_before_first_report"], "{:.3f}"),
    ("label track's first track born before the label track starts",
     lambda s: s["first_track_born_before_label"], "{:.3f}"),
    ("confirmations", lambda s: s["confirmations"], "{:d}"),
    ("confirmation latency [frames]", lambda s: s["confirm_latency_mean"], "{:.2f}"),
    ("miss rate", lambda s: s["miss_rate"], "{:.4f}"),
    ("P(miss | detected before)", lambda s: s["p_miss_after_hit"], "{:.4f}"),
    ("P(miss | missed before)", lambda s: s["p_miss_after_miss"], "{:.3f}"),
    ("interior miss runs / 1000 boxes", lambda s: s["interior_miss_runs_per_1000_boxes"],
     "{:.2f}"),
    ("interior miss run: mean length", lambda s: s["miss_run_mean"], "{:.2f}"),
    *((f"interior miss runs {a}{'' if a == b else '+' if b > 99 else f'–{b}'} frames",
       (lambda x: lambda s: s["miss_run_share"][x])(i), "{:.3f}")
      for i, (a, b) in enumerate(MISS_RUN_BINS)),
    ("unseen (missed or gated out) runs / 1000 boxes",
     lambda s: s["unseen_runs_per_1000_boxes"], "{:.2f}"),
    ("unseen run: mean length", lambda s: s["unseen_run_mean"], "{:.2f}"),
    ("P(unseen | seen before)", lambda s: s["p_unseen_after_seen"], "{:.4f}"),
    ("TP score <= α_conf (gate drop)", lambda s: s["tp_score_below_alpha_conf"], "{:.4f}"),
    ("… next to a miss (frame before or after)", lambda s: s["tp_gated_near_miss"], "{:.3f}"),
    ("… elsewhere", lambda s: s["tp_gated_elsewhere"], "{:.3f}"),
    ("TP normal score next to a miss: mean", lambda s: s["score_near_miss"], "{:.3f}"),
    ("TP score < 1", lambda s: s["tp_score_below_1"], "{:.4f}"),
    ("TP score after a gap: median", lambda s: s["tp_score_after_gap_q50"], "{:.2f}"),
    ("TP score after a gap < 1", lambda s: s["tp_score_after_gap_below_1"], "{:.3f}"),
    *((f"TP normal-score autocorrelation, lag {k}", (lambda x: lambda s: s["score_acf"][x])(k),
       "{:.3f}") for k in map(str, LAGS)),
    ("TP 2D IoU: mean", lambda s: s["iou_mean"], "{:.3f}"),
    *((f"TP 2D IoU >= {a}", (lambda x: lambda s: s["iou_share_above"][x])(a), "{:.3f}")
      for a in map(str, IOU_LEVELS)),
    *((f"TP 2D IoU normal-score autocorrelation, lag {k}",
       (lambda x: lambda s: s["iou_acf"][x])(k), "{:.3f}") for k in map(str, LAGS)),
    ("P(IoU >= 0.7): between-label-track variance share",
     lambda s: s["iou70_between_track_var_share"], "{:.3f}"),
    *((f"TP 2D IoU mean / share >= 0.9, {lo:g}{'+' if hi == math.inf else f'–{hi:g}'} m",
       (lambda x: lambda s: [s["by_range"][x]["iou_mean"], s["by_range"][x]["iou_ge_0.9"]]
        if s["by_range"][x] else None)(f"{lo:g}"), "{:.3f}") for lo, hi in REPORT_RANGE_BINS),
    *((f"median abs error x, y [m] / z [m] / l, w, h [rel] / yaw [rad], "
       f"{lo:g}{'+' if hi == math.inf else f'–{hi:g}'} m",
       (lambda k: lambda s: s["by_range"][k]["med_abs_xy"] + s["by_range"][k]["med_abs_box"]
        if s["by_range"][k] else None)(f"{lo:g}"), "{:.3f}") for lo, hi in REPORT_RANGE_BINS),
    ("error var x / y [m²]", lambda s: s["err_var"], "{:.4f}"),
    ("frame-to-frame error diff var x / y [m²]", lambda s: s["err_diff_var"], "{:.4f}"),
    ("error lag-1 correlation x / y", lambda s: s["err_lag1_corr"], "{:.3f}"),
    ("frame-to-frame error diff RMS [m]", lambda s: s["err_diff_rms"], "{:.3f}"),
    ("frame-to-frame error diff > 1 m", lambda s: s["err_diff_over_1m"], "{:.4f}"),
)


def _fmt(v, f) -> str:
    if v is None:
        return "–"
    if isinstance(v, (list, tuple)):
        return " / ".join(_fmt(x, f) for x in v)
    if isinstance(v, float) and math.isnan(v):
        return "–"
    if f == "{:d}" and isinstance(v, float):
        return f"{v:.1f}"          # a mean over seeds
    return f.format(v)


def table(results: list[dict]) -> str:
    """Markdown: one row per statistic, real / sim per comparison; then the swapped-IoU
    decomposition of the AssA proxy."""
    head = " | ".join(f"{r['detector']} {r['split']} real | sim" for r in results)
    lines = [f"| statistic | {head} |", "|---|" + "---|---|" * len(results)]
    for name, get, f in ROWS:
        cells = []
        for r in results:
            cells += [_fmt(get(r["real"]), f), _fmt(get(r["sim"]), f)]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    lines += ["", "AssA proxy by IoU threshold, tracking × box quality (real tracking, real IoU "
              "/ real tracking, sim IoU / sim tracking, real IoU / sim tracking, sim IoU):", "",
              "| detector | split | IoU >= | real/real | real/sim | sim/real | sim/sim |",
              "|---|---|---|---|---|---|---|"]
    for r in results:
        for a in (f"{x:.1f}" for x in PROXY_ALPHAS):
            v = (r["real"]["assa_proxy_by_alpha"][a], r["swapped_iou"]["real_tracking_sim_iou"][a],
                 r["swapped_iou"]["sim_tracking_real_iou"][a], r["sim"]["assa_proxy_by_alpha"][a])
            lines.append(f"| {r['detector']} | {r['split']} | {a} | " +
                         " | ".join(_fmt(x, "{:.2f}") for x in v) +      # percent
                         " |")
    return "\n".join(lines)


# ----------------------------------------------------------------------------------------
# the prototype: detection.score_coupling, fitted on the profile's own fit sequences

def near_miss(lf: Life) -> np.ndarray:
    """Car label boxes that were detected while their label track was missed the frame
    before or the frame after."""
    hit = lf.det >= 0
    out = np.zeros(len(lf), bool)
    for rows in tracks_of(lf, lf.car):
        f, h = lf.frame[rows], hit[rows]
        before = np.zeros(len(rows), bool)
        after = np.zeros(len(rows), bool)
        c = np.diff(f) == 1
        before[1:] = c & ~h[:-1]
        after[:-1] = c & ~h[1:]
        out[rows] = h & (before | after)
    return out


def score_near_miss(lf: Life) -> float | None:
    """Mean normal score (rank within the range bin) of the true positives of Car label tracks
    that were missed the frame before or the frame after: how low a detector scores a car
    it is about to lose or has just found again (0: no relation)."""
    near = near_miss(lf)
    return float(np.mean(normal_scores(lf.score, lf.r)[near])) if near.any() else None


COUPLING_FIELDS = ("score_coupling", "score_from_margin")
COUPLING_GRIDS = {"score_coupling": (0.0, 0.5, 0.8, 0.95, 0.99),
                  "score_from_margin": (0.0, 0.25, 0.5, 0.75, 1.0)}


def with_coupling(profile_path, c: float, out_path, field: str = "score_coupling") -> Path:
    """A copy of a profile file with detection.<field> = c (a COUPLING_FIELDS name)."""


    prof = read_profile(profile_path)
    prof = replace(prof, detection=replace(prof.detection, **{field: float(c)}))
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    write_profile(out_path, prof)
    return out_path


def slow_only(profile_path, out_path) -> Path:
    """A diagnostic copy of a profile (not a model): the detection and true-score persistences
    without their fast AR(1) part (weight_slow = 1), everything else as fitted."""


    prof = read_profile(profile_path)
    d, t = prof.detection, prof.true_scores
    prof = replace(prof, detection=replace(d, persistence=replace(d.persistence, weight_slow=1.0)),
                   true_scores=replace(t, persistence=replace(t.persistence, weight_slow=1.0)))
    out_path = Path(out_path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    write_profile(out_path, prof)
    return out_path


def with_head_start(src, dst, sequences, heads, score: float, seed: int = 0,
                    labels=None) -> Path:
    """A counterfactual (not a model): the detections of `src` plus, before each Car label
    track, a head start of h frames drawn from `heads` (e.g. the real detector's `head_starts`
    on the same sequences): boxes extrapolated backwards from the label's first two frames at
    constant velocity (2D box likewise, clipped), all with `score`, written to `dst`."""


    rng = np.random.default_rng(seed)
    dst = Path(dst)
    dst.mkdir(parents=True, exist_ok=True)
    heads = np.asarray(heads, np.int64)
    for seq in sequences:
        path = Path(labels or vendored.LABELS) / f"{seq}.txt.gz"
        opener = gzip.open if path.exists() else open
        path = path if path.exists() else path.with_suffix("")
        with opener(path, "rt") as fh:
            rows = [ln.split() for ln in fh if ln.split()[2:3] == ["Car"]]
        tracks: dict = {}
        for r in rows:
            tracks.setdefault(int(r[1]), []).append(r)
        src_file = sequence_file(src, seq, "detections")
        opener = gzip.open if str(src_file).endswith(".gz") else open
        with opener(src_file, "rt") as fh:
            text = [ln.rstrip("\n") for ln in fh if ln.strip()]
        with_id = len(text[0].split()) == 18 if text else True
        extra = []
        for tid in sorted(tracks):
            track = sorted(tracks[tid], key=lambda r: int(r[0]))
            h = int(rng.choice(heads)) if heads.size else 0
            f0 = int(track[0][0])
            if h <= 0 or len(track) < 2 or int(track[1][0]) != f0 + 1:
                continue
            a = np.array(track[0][6:17], float)
            v = np.array(track[1][6:17], float) - a
            v[4:7] = 0.0                                  # h, w, l stay
            for k in range(1, min(h, f0) + 1):
                x = a - k * v
                x[0:4] = np.clip(x[0:4], 0, None)
                if x[2] - x[0] < 2 or x[3] - x[1] < 2:
                    break
                head = f"{f0 - k} -1 Car -1 -1" if with_id else f"{f0 - k} Car -1 -1"
                extra.append(f"{head} {track[0][5]} " + " ".join(f"{u:.4f}" for u in x)
                             + f" {score:g}")
        out = sorted(text + extra, key=lambda ln: int(ln.split()[0]))
        (dst / f"{seq}.txt").write_text("\n".join(out) + "\n")
    return dst


def head_start_counterfactual(detector: str, seeds=(0, 1, 2), work="out/assa_gap") -> list:
    """In-sample: the replay's tracker scores (percent) with and without the real detector's
    head starts (`with_head_start`, score = the real true positives' median), per seed."""
    path = REPO_ROOT / "data" / "profiles" / f"{detector}.yaml"
    seqs = [s for s in read_profile(path).source.get("sequences", [])
            if _has(vendored.detections(detector), s)]
    cfg = tracker_config(detector)
    real = life(vendored.detections(detector), detector, seqs, config=cfg)
    heads = head_starts(real)
    score = float(np.nanmedian(real.score[real.car & (real.det >= 0)]))
    base = Path(work) / "head_start" / detector
    out = []
    for seed in seeds:
        rep = replay_folder(str(path), seqs, seed, base / f"replay-{seed}")
        cf = with_head_start(rep, base / f"with-head-{seed}", seqs, heads, score, 1000 + seed)
        row = {"seed": seed}
        for name, folder in (("replay", rep), ("with_head_start", cf)):
            lf = life(folder, detector, seqs, config=cfg)
            sm = summarise(lf, cfg)
            row[name] = {"tracker": tracker_in_percent(hota_scores(
                             folder, detector, seqs, base / f"tracks-{name}-{seed}", cfg)),
                         "first_track_born_before_label": sm["first_track_born_before_label"],
                         "label_tracks_over_90pct_reported":
                             sm["label_tracks_over_90pct_reported"]}
        out.append(row)
    real_scores = tracker_in_percent(hota_scores(vendored.detections(detector), detector, seqs,
                                                 base / "tracks-real", cfg))
    return [{"real": real_scores, "real_head_share": float(np.mean(heads > 0)),
             "real_head_median": float(np.median(heads[heads > 0])) if (heads > 0).any()
             else 0.0}] + out


def fit_score_coupling(detector: str, grid=None, seed: int = 100, work="out/assa_gap",
                       field: str = "score_coupling") -> dict:
    """detection.<field> (score_coupling or score_from_margin) by simulated moments on the
    profile's fit sequences
    (train-minus-val): the c at which a replay (seed `seed`, not an evaluation seed) scores the
    true positives next to a miss as low as the real detector does (`score_near_miss`),
    interpolated linearly on `grid`. The tracker is not involved."""
    path = REPO_ROOT / "data" / "profiles" / f"{detector}.yaml"
    seqs = [s for s in read_profile(path).source.get("sequences", [])
            if _has(vendored.detections(detector), s)]
    target = score_near_miss(life(vendored.detections(detector), detector, seqs))
    grid = COUPLING_GRIDS[field] if grid is None else grid
    curve = []
    for c in grid:
        tag = f"{detector}-{field}{c:g}"
        prof = with_coupling(path, c, Path(work) / "coupling" / f"{tag}.yaml", field)
        folder = replay_folder(str(prof), seqs, seed, Path(work) / "coupling" / tag)
        curve.append(score_near_miss(life(folder, detector, seqs)))
    x, y = np.asarray(grid, float), np.asarray(curve, float)
    order = np.argsort(-y)                          # the statistic falls as c grows
    c = float(np.interp(target, y[order][::-1], x[order][::-1])) if np.isfinite(target) else 0.0
    return {"detector": detector, "field": field, "target": target, "grid": list(grid),
            "curve": curve, "value": round(c, 3)}


def mean_tree(items: list):
    """The element-wise mean of equally shaped nested dicts / lists of numbers (None where any
    is None; other leaves from the first)."""
    first = items[0]
    if isinstance(first, dict):
        return {k: mean_tree([x[k] for x in items]) for k in first}
    if isinstance(first, list) and first and all(isinstance(v, (int, float, type(None), list,
                                                                dict)) for v in first):
        return [mean_tree([x[i] for x in items]) for i in range(len(first))]
    if isinstance(first, (int, float)) and not isinstance(first, bool):
        if any(x is None for x in items):
            return None
        m = float(np.mean(items))
        return int(round(m)) if isinstance(first, int) and all(x == first for x in items) else m
    return first


def run(detectors=("casa", "pointrcnn"), splits=("fit",), seeds: int = 1, profile_dir=None,
        work="out/assa_gap", progress=None) -> list[dict]:
    """`compare` per detector and split (the simulated side's mean over replay seeds 0..N-1),
    with the profiles of `profile_dir` (default data/profiles); replays go to `work`."""
    res = []
    for det in detectors:
        for split in splits:
            prof = Path(profile_dir) / f"{det}.yaml" if profile_dir else None
            runs = [compare(det, split, k, work, prof) for k in range(seeds)]
            res.append(mean_tree(runs) if len(runs) > 1 else runs[0])
            res[-1]["seeds"] = seeds
            if progress:
                progress(f"{det} {split}: done")
    return res


def write_report(results: list[dict], out) -> str:
    """out/results.json ({"results": [...], "units"}: the tracker's scores and the AssA
    proxies in percent); the tables (Markdown) of the results."""
    Path(out).mkdir(parents=True, exist_ok=True)
    (Path(out) / "results.json").write_text(
        json.dumps({"results": results, "units": dict(UNITS)}, indent=1))
    return table(results)


def _read(path, key: str):
    """A results file's list: {key: [...], "units"} as written now, or a bare list as written
    before rates were percent (None: convert); another `units` is a ConfigError."""
    p = Path(path)
    data = json.loads(p.read_text(encoding="utf-8"))
    if isinstance(data, list):
        return data, None
    if not current(data, str(p)) or key not in data:
        from sim.base.errors import ConfigError  # start-up: loads sim.base.errors

        raise ConfigError(str(p), "units" if key in data else key, repr(UNITS),
                          data.get("units"))
    return data[key], UNITS


def read_results(path) -> list[dict]:
    """The results of run() back from OUT/results.json (table() on them prints the tables run
    printed); one written before rates were percent (a bare list, fractions) is converted."""
    results, units = _read(path, "results")
    if units:
        return results
    return [{**r, "real": summary_in_percent(r["real"]), "sim": summary_in_percent(r["sim"]),
             "swapped_iou": _proxies_in_percent(r["swapped_iou"])} for r in results]


def read_head_start(path) -> list:
    """head_start_counterfactual's rows back from OUT/head_start_<det>.json; one written before
    rates were percent (a bare list, fractions) is converted."""
    rows, units = _read(path, "rows")
    if units:
        return rows
    first, rest = rows[0], rows[1:]
    return [{**first, "real": tracker_in_percent(first["real"])}] + [
        {**row, **{k: {**row[k], "tracker": tracker_in_percent(row[k]["tracker"])}
                   for k in ("replay", "with_head_start")}} for row in rest]


def head_start_text(det: str, res: list) -> str:
    """The lines `--head-start` prints for one detector (scores in percent)."""
    r0 = res[0]
    lines = [f"{det}: real HOTA {r0['real']['HOTA']:.2f} AssA "
             f"{r0['real']['AssA']:.2f}; real head starts: share "
             f"{r0['real_head_share']:.3f}, median {r0['real_head_median']:.0f} frames"]
    for row in res[1:]:
        cells = [f"{k} HOTA {row[k]['tracker']['HOTA']:.2f} AssA "
                 f"{row[k]['tracker']['AssA']:.2f} DetA "
                 f"{row[k]['tracker']['DetA']:.2f} (born before "
                 f"{row[k]['first_track_born_before_label']:.3f}, >90 % reported "
                 f"{row[k]['label_tracks_over_90pct_reported']})"
                 for k in ("replay", "with_head_start")]
        lines.append(f"  seed {row['seed']}: " + "; ".join(cells))
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m sim.experiments.assa_gap", description=__doc__.split("\n\n")[0]
    )
    ap.add_argument("--detectors", nargs="+", default=["casa", "pointrcnn"])
    ap.add_argument("--split", nargs="+", default=["fit"], choices=["fit", "val"])
    ap.add_argument("--seeds", type=int, default=1, help="replay seeds 0..N-1; the tables show "
                    "the simulated side's mean over them (default 1)")
    ap.add_argument("--profile-dir", default=None, help="folder of <detector>.yaml profiles "
                    "(default: data/profiles)")
    ap.add_argument("--out", default="out/assa_gap", help="replays and results.json go here")
    ap.add_argument("--fit-coupling", nargs="?", const="score_coupling", choices=COUPLING_FIELDS,
                    help="fit detection.score_coupling (or score_from_margin) on each "
                    "detector's fit sequences and compare with the coupled profiles (written to "
                    "OUT/coupling/<detector>.yaml) instead of data/profiles")
    ap.add_argument("--slow-only", action="store_true", help="diagnostic: compare with copies "
                    "of the profiles whose detection and score persistences lack their fast part "
                    "(written to OUT/slow_only/<detector>.yaml)")
    ap.add_argument("--head-start", action="store_true", help="counterfactual, in-sample: the "
                    "replays with and without the real detector's head starts before the label "
                    "tracks (seeds 0..N-1), tracker scores only")
    a = ap.parse_args(argv)
    if a.head_start:
        for det in a.detectors:
            res = head_start_counterfactual(det, range(a.seeds), a.out)
            print(head_start_text(det, res))
            Path(a.out).mkdir(parents=True, exist_ok=True)
            (Path(a.out) / f"head_start_{det}.json").write_text(
                json.dumps({"rows": res, "units": dict(UNITS)}, indent=1))
        return 0
    if a.slow_only:
        a.profile_dir = str(Path(a.out) / "slow_only")
        for det in a.detectors:
            slow_only(REPO_ROOT / "data" / "profiles" / f"{det}.yaml",
                      Path(a.profile_dir) / f"{det}.yaml")
    if a.fit_coupling:
        a.profile_dir = str(Path(a.out) / "coupling")
        for det in a.detectors:
            fit = fit_score_coupling(det, work=a.out, field=a.fit_coupling)
            print(json.dumps(fit), file=sys.stderr)
            with_coupling(REPO_ROOT / "data" / "profiles" / f"{det}.yaml", fit["value"],
                          Path(a.profile_dir) / f"{det}.yaml", a.fit_coupling)
    res = run(a.detectors, a.split, a.seeds, a.profile_dir, a.out,
              progress=lambda m: print(m, file=sys.stderr))
    print(write_report(res, a.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
