"""Does the fitted detector model generalise? Leave-one-detector-out over the profile's design
choices, and the statistics behind the sim-to-real certificate's known misses (issue 25, items 3
and 4) -> reports/sim_to_real_generalisation/README.md.

    python -m sim.experiments.generalisation --seeds 2 --work out/generalisation \
        --out reports/sim_to_real_generalisation

Each CHOICE is a design decision of the profile model taken while looking at the four vendored
detectors, with a real alternative (a profile field or a refit switch):

    error_scale     per range bin (shipped)       vs the pooled error_scale at every range
    volatility      shared per-object error scale κ (shipped) vs κ = 0
    head_start      head start on (shipped)       vs refit with --head-start-preset none

For a held-out detector H the choice is decided with the other three detectors only, and only on
their fit sequences (train-minus-val): each setting's replays of those sequences against the
real files (the sim-to-real in-sample check), loss = mean over the three detectors and both
tracker variants of |ΔHOTA| + |ΔMOTA| (sim − real, points, mean over seeds); the alternative is
chosen only when its loss is lower. H is then judged on val with the chosen and the shipped
setting. Nothing is fitted on val and no choice reads a val score. Every arm (real files or one
replay seed, per detector, sequence set and setting) is cached as JSON in the work folder, so a
rerun only computes what is missing.

The page's second half sets the statistics behind the level certificate's known misses side by
side, real vs replay on val (shipped profiles): the tracker's FP / FN split and confirmation
latency, the validity latency of the preset's α_legit (validity_latency), the misses between a
label's first and last detection and the scores after them (miss_episodes), false boxes and
per-range recall; and splits each effect's miss (code choices, validity) into its two arms'
level misses (the validity's off arm: `robmot-no-validity`, for OFF_DETECTORS).
"""
from __future__ import annotations

import argparse
import contextlib
import json
import math
import shutil
import time
import warnings
from dataclasses import replace
from pathlib import Path

import numpy as np

from robmot.config import PRESETS, preset
from robmot.config import VARIANTS as TRACKER_VARIANTS
from robmot.validity import certainty_increment
from sim.base.detectors import DETECTOR_NAMES, DETECTORS
from sim.base.paths import REPO_ROOT
from sim.base.pool import worker_pool
from sim.experiments.sim_to_real import (
    METRICS,
    RECALL_BINS,
    VARIANTS,
    _has,
    detector_stats,
    mean_ci,
    replay_folder,
    track_and_score,
)
from sim.fit.observations import FALSE, TRUE, collect
from sim.io import vendored
from sim.io.files import write_atomic
from sim.io.outdir import REPORT, check_target, staged
from sim.kitti.evaluate import KittiEvaluation
from sim.kitti.splits import label_sequences, resolve_split
from sim.kitti.track import track_folder, tracker_writing
from sim.metrics.units import UNITS, in_percent, read_json
from sim.sensor.fitted import read_profile, write_profile

# choice -> (what it is, the shipped setting, the alternative, the statistic it targets:
# (variant or "stats", key, label))
CHOICES = {   # in the order they are computed
    "head_start": ("head start of a replayed car before its label", "fitted share and length",
                   "none (refit with --head-start-preset none)",
                   ("robmot", "confirm_latency_frames", "confirmation latency `robmot` [frames]")),
    "episodes": ("the detection latent's persistence (misses in episodes)",
                 "a slow and a fast AR(1)", "the slow AR(1) alone (weight_slow = 1)",
                 ("stats", "miss_runs_per_100", "miss runs per 100 tracked label boxes")),
    "volatility": ("per-object error scale shared by the seven channels", "κ fitted",
                   "κ = 0", ("robmot-code", "AssA", "AssA `robmot-code`")),
    "error_scale": ("box-error scale", "per range bin (0, 20, 40, 60+ m)",
                    "pooled error_scale", ("robmot-code", "LocA", "LocA `robmot-code`")),
}


# ----------------------------------------------------------------------------------------
# profiles of each setting

def setting_profile(det: str, choice: str | None, work: Path) -> Path:
    """The profile file of a detector under a choice's alternative (None: the shipped one)."""
    shipped = REPO_ROOT / "data" / "profiles" / f"{det}.yaml"
    if choice is None:
        return shipped
    path = work / "profiles" / f"{det}-{choice}.yaml"
    if path.exists():
        return path
    prof = read_profile(shipped)
    if choice == "error_scale":
        alt = replace(prof, localisation=replace(prof.localisation, error_scale_range_edges_m=(),
                                                 error_scale_by_range=()), path="")
    elif choice == "episodes":
        det_ = prof.detection
        alt = replace(prof, detection=replace(det_, persistence=replace(det_.persistence,
                                                                        weight_slow=1.0)),
                      path="")
    elif choice == "volatility":
        alt = replace(prof, localisation=replace(prof.localisation, volatility=0.0), path="")
    elif choice == "head_start":
        from sim.fit.profile import fit_profile  # start-up: loads sim.fit.profile
        alt, _ = fit_profile(vendored.LABELS, vendored.detections(det), vendored.CALIB,
                             split="train-minus-val", name=det, head_start_preset=False,
                             command=f"robmot fit-profile ... --head-start-preset none ({det})")
        if list(alt.source["sequences"]) != list(prof.source["sequences"]):
            raise RuntimeError(f"{det}: the refit's sequences differ from the shipped profile's")
    else:
        raise ValueError(f"unknown choice {choice!r}")
    path.parent.mkdir(parents=True, exist_ok=True)
    write_profile(path, alt)
    return path


# ----------------------------------------------------------------------------------------
# one arm: the real files or one replay seed, tracked, scored and measured

def validity_latency(obs, alpha: float) -> dict:
    """Per Car label track, the frames from its label's first frame until the certainty score
    of the paper's validity (robmot/validity.py: s' = max(s, 0.01), f grows by s'e^(−d) − d/s'
    per associated box after d missed frames) summed over its matched boxes passes α_legit —
    as if one track held every box the detector matched to it. Median over the tracks that
    pass, and the share that never do."""
    car = np.flatnonzero(obs.l_kind == "Car")
    key = obs.l_seq[car].astype(np.int64) * (1 << 32) + obs.l_id[car].astype(np.int64)
    order = car[np.lexsort((obs.l_frame[car], key))]
    key = obs.l_seq[order].astype(np.int64) * (1 << 32) + obs.l_id[order].astype(np.int64)
    cut = np.flatnonzero(np.r_[True, np.diff(key) != 0, True])
    lat, never = [], 0
    for a, b in zip(cut[:-1], cut[1:], strict=True):
        rows = order[a:b]
        f0 = int(obs.l_frame[rows[0]])
        hit = rows[obs.l_det[rows] >= 0]
        cert, last, done = None, None, None
        for r in hit:
            fr, s = int(obs.l_frame[r]), float(obs.d_score[obs.l_det[r]])
            if cert is None:
                cert = max(s, 0.01)
            else:
                cert += float(certainty_increment(s, fr - last - 1.0))
            last = fr
            if cert > alpha:
                done = fr - f0
                break
        if done is None:
            never += 1
        else:
            lat.append(done)
    n = len(lat) + never
    return {"median": float(np.median(lat)) if lat else None,
            "mean": float(np.mean(lat)) if lat else None,
            "never_share": never / n if n else None, "tracks": n}


def extra_stats(det_dir, sequences, labels, det: str) -> dict:
    """Statistics the known misses need beyond detector_stats: the validity latency of the
    detector's preset, the true-positive score's share of its variance between label tracks,
    the share of true positives below 1 (a score that adds little certainty), and the score
    of the false boxes in long runs."""
    obs = collect(labels or vendored.LABELS, det_dir, vendored.CALIB, sequences)
    out = {"validity_latency": validity_latency(obs, PRESETS[det]["alpha_legit"])}
    tp = np.flatnonzero(obs.d_class == TRUE)
    s = obs.d_score[tp].astype(float)
    lab = obs.d_label[tp]
    key = obs.l_seq[lab].astype(np.int64) * (1 << 32) + obs.l_id[lab].astype(np.int64)
    _, inv, cnt = np.unique(key, return_inverse=True, return_counts=True)
    means = np.bincount(inv, s) / cnt
    out["score_between_share"] = float(np.var(means[inv]) / np.var(s)) if s.size > 1 else None
    out["tp_below_1"] = float(np.mean(s < 1.0)) if s.size else None
    out["fp_above_0"] = float(np.mean(obs.d_score[obs.d_class == FALSE] > 0))
    out.update(miss_episodes(obs))
    return out


def miss_episodes(obs) -> dict:
    """How a Car label track's misses come, between its first and last detected frame: the
    share of those misses in runs of 3 frames or more, missed runs per 100 such label boxes,
    and the share of the boxes after a miss that score below 1 (each adds d/s' of penalty to
    the paper's certainty score)."""
    car = np.flatnonzero(obs.l_kind == "Car")
    key = obs.l_seq[car].astype(np.int64) * (1 << 32) + obs.l_id[car].astype(np.int64)
    order = car[np.lexsort((obs.l_frame[car], key))]
    key = obs.l_seq[order].astype(np.int64) * (1 << 32) + obs.l_id[order].astype(np.int64)
    cut = np.flatnonzero(np.r_[True, np.diff(key) != 0, True])
    runs, boxes, after = [], 0, []
    for a, b in zip(cut[:-1], cut[1:], strict=True):
        rows = order[a:b]
        hit = np.flatnonzero(obs.l_det[rows] >= 0)
        if hit.size < 2:
            continue
        inner = obs.l_det[rows[hit[0]:hit[-1] + 1]] >= 0
        boxes += inner.size
        k = 0
        for j, h in enumerate(inner):
            if not h:
                k += 1
            elif k:
                runs.append(k)
                after.append(float(obs.d_score[obs.l_det[rows[hit[0] + j]]]))
                k = 0
    runs_a = np.asarray(runs, float)
    return {"miss_long_share": float(runs_a[runs_a >= 3].sum() / runs_a.sum()) if runs else None,
            "miss_runs_per_100": 100 * len(runs) / boxes if boxes else None,
            "after_miss_below_1": float(np.mean(np.asarray(after) < 1.0)) if after else None}


OUT = "reports/sim_to_real_generalisation"   # not reports/sim_to_real: `robmot sim-to-real`
                                            # replaces that folder whole and refuses others' files
OFF = "val-novalidity"     # val, tracked by `robmot` without the validity (its effect's off arm)
OFF_DETECTORS = ("pointrcnn", "second")     # the validity effects issue 25 names as missed


def track_one(det_dir, det: str, sequences, work: Path, evaluation, variant: str) -> dict:
    """{variant: scores} of one tracker variant (the paper's writing), as track_and_score
    (rates in percent)."""
    cfg = preset(det, **TRACKER_VARIANTS[variant])
    tracks = work / variant
    if tracks.exists():
        shutil.rmtree(tracks)
    track_folder(det_dir, tracks, cfg, vendored.CALIB, None, tracker_writing("robmot"),
                 sequences=sequences)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")     # a sequence without rows is scored as empty
        res = evaluation.evaluate(tracks, by_range=False)
    s, m = res.combined.summary, res.combined.measures
    return {variant: {**in_percent({k: float(s[k]) for k in METRICS}),
                      "confirm_latency_frames": m["confirm_latency_frames"]}}


def arm_key(det: str, where: str, choice: str | None, seed: int | None) -> str:
    if seed is None:
        return f"{det}-{where}-real"
    return f"{det}-{where}-{choice or 'shipped'}-seed{seed}"


def _arm(args) -> tuple[str, dict]:
    key, det, where, choice, seed, seqs, work = args
    work = Path(work)
    t0 = time.perf_counter()
    scratch = work / "scratch" / key
    if seed is None:
        folder, labels = vendored.detections(det), None
    else:
        folder = replay_folder(str(setting_profile(det, choice, work)), seqs, seed,
                               scratch / "det")
        labels = folder / "labels"
    with KittiEvaluation(labels or vendored.LABELS, ",".join(seqs), None) as ev:
        if where == OFF:
            scores = track_one(folder, det, seqs, scratch, ev, "robmot-no-validity")
        else:
            scores = track_and_score(folder, det, seqs, scratch, ev)
    stats = {}                 # the misses' statistics: val, real and shipped only
    if where == "val" and choice is None:
        stats = {**detector_stats(folder, seqs, labels=labels),
                 **extra_stats(folder, seqs, labels, det)}
    elif where == "val" and CHOICES[choice][3][0] == "stats":    # the choice's own statistic
        stats = miss_episodes(collect(labels, folder, vendored.CALIB, seqs))
    out = {"key": key, "scores": scores, "stats": stats, "seconds": time.perf_counter() - t0,
           "units": dict(UNITS)}
    write_atomic(work / "arms" / f"{key}.json", json.dumps(out) + "\n")
    shutil.rmtree(scratch, ignore_errors=True)
    return key, out


def read_arm(path: Path) -> dict:
    """A cached arm (work/arms/KEY.json) with its scores' rates in percent: one cached before
    rates were percent (no `units` field, fractions) is converted; the detector statistics
    (`stats`) are as measured (fractions, counts)."""
    return read_json(path, lambda arm: {**arm, "scores": in_percent(arm["scores"]),
                                        "units": dict(UNITS)})


def sequences_of(det: str) -> dict:
    """{"val": the val sequences the real detector has files for, "fit": its profile's}."""
    val = resolve_split("val", list(label_sequences(vendored.LABELS)), str(vendored.LABELS))
    prof = read_profile(REPO_ROOT / "data" / "profiles" / f"{det}.yaml")
    folder = vendored.detections(det)
    return {"val": [s for s in val if _has(folder, s)],
            "fit": [s for s in prof.source["sequences"] if _has(folder, s)]}


def run(detectors=DETECTORS, choices=tuple(CHOICES), seeds: int = 2, work="out/generalisation",
        workers: int = 2, progress=print) -> dict:
    """Every arm the table and the misses need ({key: arm}), computing only those not cached."""
    work = Path(work)
    (work / "arms").mkdir(parents=True, exist_ok=True)
    jobs = [(det, where, None, None) for det in detectors for where in ("fit", "val")]
    jobs += [(det, where, None, k) for det in detectors for where in ("fit", "val")
             for k in range(seeds)]
    jobs += [(det, OFF, None, k) for det in detectors if det in OFF_DETECTORS
             for k in (None, *range(seeds))]
    for choice in choices:                    # then each alternative, in CHOICES' order
        jobs += [(det, where, choice, k) for det in detectors for where in ("fit", "val")
                 for k in range(seeds)]
    todo, arms = [], {}
    for det, where, choice, seed in jobs:
        key = arm_key(det, where, choice, seed)
        f = work / "arms" / f"{key}.json"
        if f.exists():
            arms[key] = read_arm(f)
        else:
            todo.append((key, det, where, choice, seed, sequences_of(det)[where[:3]],
                         str(work)))
    for _, det, _, choice, _, _, _ in todo:       # profiles first (a refit is not re-entrant)
        setting_profile(det, choice, work)
    t0 = time.perf_counter()
    progress(f"{len(arms)} arms cached, {len(todo)} to compute", flush=True)
    with contextlib.ExitStack() as stack:      # a pool only for workers > 1
        runner = map if workers <= 1 else stack.enter_context(worker_pool(workers)).map
        for i, (key, arm) in enumerate(runner(_arm, todo)):
            arms[key] = arm
            hota = " / ".join(f"{v['HOTA']:.2f}" for v in arm["scores"].values())
            progress(f"[{i + 1}/{len(todo)}] {key}: HOTA {hota} "
                     f"({time.perf_counter() - t0:.0f} s)", flush=True)
    return arms


# ----------------------------------------------------------------------------------------
# the leave-one-detector-out table

def _score(arm: dict, variant: str, metric: str) -> float:
    return arm["scores"][variant][metric]          # rates in percent (track_and_score)


def deltas(arms: dict, det: str, where: str, choice: str | None, seeds: int) -> dict:
    """{(variant, metric): sim − real, mean over seeds} and the targeted statistic."""
    real = arms[arm_key(det, where, None, None)]
    sims = [arms[arm_key(det, where, choice, k)] for k in range(seeds)]
    out = {}
    for v in VARIANTS:
        for m in ("HOTA", "MOTA"):
            out[(v, m)] = float(np.mean([_score(a, v, m) for a in sims])) - _score(real, v, m)
    return out


def loss(d: dict) -> float:
    """The selection's loss of one detector: mean over variants of |ΔHOTA| + |ΔMOTA|."""
    return float(np.mean([abs(d[(v, "HOTA")]) + abs(d[(v, "MOTA")]) for v in VARIANTS]))


def choose(arms: dict, held_out: str, detectors, choice: str, seeds: int) -> dict:
    """The setting for `held_out`, decided on the other detectors' fit sequences only."""
    others = [d for d in detectors if d != held_out]
    ship = float(np.mean([loss(deltas(arms, d, "fit", None, seeds)) for d in others]))
    alt = float(np.mean([loss(deltas(arms, d, "fit", choice, seeds)) for d in others]))
    return {"others": others, "loss_shipped": ship, "loss_alt": alt,
            "chosen": choice if alt < ship else None}


def target_stat(arms: dict, det: str, choice: str | None, which: tuple, seeds: int) -> tuple:
    """(real, sim mean) of the statistic a choice targets, on val."""
    variant, key, _ = which
    real = arms[arm_key(det, "val", None, None)]
    sims = [arms[arm_key(det, "val", choice, k)] for k in range(seeds)]
    if variant == "stats":
        return real["stats"].get(key), float(np.mean([a["stats"].get(key) for a in sims]))
    return _score(real, variant, key), float(np.mean([_score(a, variant, key) for a in sims]))


def loo_table(arms: dict, detectors, choices, seeds: int) -> list[dict]:
    rows = []
    for choice in choices:
        for det in detectors:
            c = choose(arms, det, detectors, choice, seeds)
            ship = deltas(arms, det, "val", None, seeds)
            alt = deltas(arms, det, "val", choice, seeds)
            chosen = alt if c["chosen"] else ship
            real, st_ship = target_stat(arms, det, None, CHOICES[choice][3], seeds)
            _, st_alt = target_stat(arms, det, choice, CHOICES[choice][3], seeds)
            rows.append({"choice": choice, "held_out": det, **c, "val_shipped": ship,
                         "val_alt": alt, "val_chosen": chosen, "stat_real": real,
                         "stat_shipped": st_ship, "stat_alt": st_alt,
                         "stat_chosen": st_alt if c["chosen"] else st_ship})
    return rows


# ----------------------------------------------------------------------------------------
# report

def _n(x, nd=2, sign=False) -> str:
    if x is None or (isinstance(x, float) and math.isnan(x)):
        return "–"
    return f"{x:+.{nd}f}" if sign else f"{x:.{nd}f}"


def _cells(d: dict) -> str:
    return " / ".join(f"{d[(v, m)]:+.2f}" for v in VARIANTS for m in ("HOTA", "MOTA"))


def _mean_arm(arms, det, where, choice, seeds, f):
    vals = [f(arms[arm_key(det, where, choice, k)]) for k in range(seeds)]
    vals = [v for v in vals if v is not None]
    return mean_ci(vals) if vals else (None, None)


PAIRS = {"DetA / AssA `robmot`": (("robmot", "DetA"), ("robmot", "AssA")),
         "FP / FN `robmot`": (("robmot", "FP"), ("robmot", "FN")),
         "FP / FN `robmot-code`": (("robmot-code", "FP"), ("robmot-code", "FN"))}


def _metric(variant: str, metric: str):
    return lambda a: _score(a, variant, metric)


def _recall(b: int):
    return lambda a: a["stats"]["recall_by_range"][b]


def misses_section(arms: dict, detectors, seeds: int) -> list[str]:
    """The statistics behind the known misses, real vs replay (shipped profiles, val)."""
    out = ["## The known misses: the statistics behind them (val, real | replay, shipped "
           f"profiles, {seeds} seeds)", "",
           "Each row is one measured quantity, the real detector's files against the "
           "replays' mean over seeds (their lowest–highest in brackets). *Validity latency* "
           "is the frames from a Car label's first frame until the certainty score of the "
           "paper's validity rule (`robmot/validity.py`, the detector's preset α_legit) "
           "summed over the boxes the detector matched to that label passes α_legit, as if "
           "one track held them all; *never* is the share of label tracks whose boxes never "
           "pass it. *Score variance between tracks* is the share of the true-positive score "
           "variance that lies between label tracks (1: a car scores the same all its life). "
           "*Miss runs* count the frames a label is missed between its first and its last "
           "detected frame.", ""]
    rows = [
        ("HOTA `robmot`", lambda a: _score(a, "robmot", "HOTA")),
        ("MOTA `robmot`", lambda a: _score(a, "robmot", "MOTA")),
        ("MOTA `robmot-code`", lambda a: _score(a, "robmot-code", "MOTA")),
        ("DetA / AssA `robmot`", None),
        ("FP / FN `robmot`", None),
        ("FP / FN `robmot-code`", None),
        ("confirmation latency `robmot` [frames]",
         lambda a: a["scores"]["robmot"]["confirm_latency_frames"]),
        ("validity latency, median [frames]", lambda a: a["stats"]["validity_latency"]["median"]),
        ("validity latency, mean [frames]", lambda a: a["stats"]["validity_latency"]["mean"]),
        ("label tracks never passing α_legit",
         lambda a: a["stats"]["validity_latency"]["never_share"]),
        ("true positives scoring < 1", lambda a: a["stats"]["tp_below_1"]),
        ("score variance between tracks", lambda a: a["stats"]["score_between_share"]),
        ("miss runs per 100 tracked label boxes", lambda a: a["stats"].get("miss_runs_per_100")),
        ("share of those misses in runs of 3+ frames",
         lambda a: a["stats"].get("miss_long_share")),
        ("boxes after a miss scoring < 1", lambda a: a["stats"].get("after_miss_below_1")),
        ("false boxes scoring > 0", lambda a: a["stats"]["fp_above_0"]),
        ("false boxes a frame, score > 0", lambda a: a["stats"]["false_per_frame_pos"]),
        ("false-box runs 11+ frames a frame",
         lambda a: a["stats"]["runs_per_frame"] * sum(a["stats"]["run_lengths"][4:])),
    ] + [(f"recall {lo:g}–{hi:g} m".replace("–inf", "+"), _recall(b))
         for b, (lo, hi) in enumerate(RECALL_BINS)]
    out += ["| statistic | " + " | ".join(DETECTOR_NAMES.get(d, d) for d in detectors) + " |",
            "|---|" + "---|" * len(detectors)]
    for label, f in rows:
        cells = []
        for det in detectors:
            real = arms[arm_key(det, "val", None, None)]
            if f is None:
                pair = [_metric(v, m) for v, m in PAIRS[label]]
                nd = 1 if "FP" in label else 2
                cells.append(" ; ".join(
                    f"{_n(g(real), nd)} \\| "
                    f"{_n(_mean_arm(arms, det, 'val', None, seeds, g)[0], nd)}" for g in pair))
                continue
            nd = 3 if ("share" in label or "recall" in label or "scoring" in label or
                       "never" in label or "variance" in label or "a frame" in label) else 2
            vals = [f(arms[arm_key(det, "val", None, k)]) for k in range(seeds)]
            vals = [v for v in vals if v is not None]
            span = f" ({_n(min(vals), nd)}–{_n(max(vals), nd)})" if len(vals) > 1 else ""
            cells.append(f"{_n(f(real), nd)} \\| {_n(float(np.mean(vals)) if vals else None, nd)}"
                         f"{span}")
        out.append(f"| {label} | " + " | ".join(cells) + " |")
    return out


def _d(arms, det, where, variant, metric, seeds) -> tuple[float, float, float]:
    """(real, replay mean, replay − real) of one score on val."""
    real = _score(arms[arm_key(det, where, None, None)], variant, metric)
    sim = float(np.mean([_score(arms[arm_key(det, where, None, k)], variant, metric)
                         for k in range(seeds)]))
    return real, sim, sim - real


def effects_section(arms: dict, detectors, seeds: int) -> list[str]:
    """The code-choices and validity effects, real | replay, split into the two arms' level
    misses: effect(replay) − effect(real) = Δ(on arm) − Δ(off arm), Δ = replay − real."""
    out = ["## The effects' misses are the arms' level misses", "",
           "An effect is the difference of two arms, so its miss (replay − real) is the "
           "difference of the two arms' level misses (Δ = replay − real, HOTA points, val, "
           f"shipped profiles, {seeds} seeds). Code choices = `robmot-code` − `robmot`; "
           "validity = `robmot` − `robmot-no-validity` (the same tracker without the validity "
           "mechanism: score threshold and max-age).", "",
           "| detector | code choices real \\| replay | miss | Δ `robmot-code` | Δ `robmot` | "
           "ΔAssA `robmot-code` / `robmot` | validity real \\| replay | miss | "
           "Δ `robmot-no-validity` | FN `robmot-no-validity` real \\| replay |",
           "|---|---|---|---|---|---|---|---|---|---|"]
    for det in detectors:
        on_r, on_s, on_d = _d(arms, det, "val", "robmot", "HOTA", seeds)
        co_r, co_s, co_d = _d(arms, det, "val", "robmot-code", "HOTA", seeds)
        aa_c = _d(arms, det, "val", "robmot-code", "AssA", seeds)[2]
        aa_o = _d(arms, det, "val", "robmot", "AssA", seeds)[2]
        cells = [f"{co_r - on_r:+.2f} \\| {co_s - on_s:+.2f}",
                 f"{(co_s - on_s) - (co_r - on_r):+.2f}",
                 f"{co_d:+.2f}", f"{on_d:+.2f}", f"{aa_c:+.2f} / {aa_o:+.2f}"]
        if all(arm_key(det, OFF, None, k) in arms for k in (None, *range(seeds))):
            of_r, of_s, of_d = _d(arms, det, OFF, "robmot-no-validity", "HOTA", seeds)
            fn = _d(arms, det, OFF, "robmot-no-validity", "FN", seeds)
            cells += [f"{on_r - of_r:+.2f} \\| {on_s - of_s:+.2f}",
                      f"{(on_s - of_s) - (on_r - of_r):+.2f}", f"{of_d:+.2f}",
                      f"{fn[0]:.0f} \\| {fn[1]:.0f}"]
        else:
            cells += ["–"] * 4
        out.append(f"| {DETECTOR_NAMES.get(det, det)} | " + " | ".join(cells) + " |")
    return out


def _st(arms, det, key, seeds, where="val") -> tuple:
    """(real, replay mean) of a detector statistic (a dotted key into stats) or a score
    ("variant:metric")."""
    if ":" in key:
        v, m = key.split(":")
        r, sm, _ = _d(arms, det, where, v, m, seeds)
        return r, sm

    def get(a):
        x = a["stats"]
        if key == "long_false_runs":
            return x["runs_per_frame"] * sum(x["run_lengths"][4:])
        for k in key.split("."):
            x = x[int(k)] if isinstance(x, list) else x[k]
        return x
    return (get(arms[arm_key(det, where, None, None)]),
            float(np.mean([get(arms[arm_key(det, where, None, k)]) for k in range(seeds)])))


def _rs(arms, det, key, seeds, nd=2, where="val") -> str:
    r, m = _st(arms, det, key, seeds, where)
    return f"{r:.{nd}f} | {m:.{nd}f}"


def explanations(arms: dict, seeds: int) -> list[str]:
    """Each known miss of issue 25 with the statistics beside it (real | replay, val)."""
    a = arms
    rs = lambda det, key, nd=2: _rs(a, det, key, seeds, nd)  # noqa: E731
    dd = lambda det, v, m: _d(a, det, "val", v, m, seeds)[2]  # noqa: E731
    out = ["## Each known miss and the statistic behind it", "",
           f"Real | replay on val ({seeds} seeds; the certificate's figures, 5 seeds, in "
           "brackets). Every number is in the tables above.", ""]
    long_runs = "; ".join(f"{DETECTOR_NAMES[d]} {rs(d, 'long_false_runs', 3)}"
                          for d in DETECTORS)
    fp_code = "; ".join(f"{DETECTOR_NAMES[d]} {rs(d, 'robmot-code:FP', 0)}" for d in DETECTORS)
    lat = "robmot:confirm_latency_frames"
    val_slower = _st(a, "second", lat, seeds)[0] - _st(a, "second", lat, seeds, "fit")[0]
    fp_fit = "; ".join(f"{DETECTOR_NAMES[d]} {_rs(a, d, 'robmot-code:FP', seeds, 0, 'fit')}"
                       for d in DETECTORS)
    runs = "; ".join(f"{DETECTOR_NAMES[d]} {rs(d, 'miss_runs_per_100')}" for d in DETECTORS)
    long3 = "; ".join(f"{DETECTOR_NAMES[d]} {rs(d, 'miss_long_share', 3)}" for d in DETECTORS)
    after = "; ".join(f"{DETECTOR_NAMES[d]} {rs(d, 'after_miss_below_1', 3)}"
                      for d in DETECTORS)
    between = "; ".join(f"{DETECTOR_NAMES[d]} {rs(d, 'score_between_share', 3)}"
                        for d in DETECTORS)
    out += [
        f"- **SECOND `robmot`** (ΔHOTA {dd('second', 'robmot', 'HOTA'):+.2f}, ΔMOTA "
        f"{dd('second', 'robmot', 'MOTA'):+.2f} [+3.64 / +7.07]) — *explained in part*. The "
        f"replay's online tracker confirms a car {_gap(a, 'second', seeds):.1f} frames sooner "
        f"(confirmation latency {rs('second', 'robmot:confirm_latency_frames', 1)}; FN "
        f"{rs('second', 'robmot:FN', 0)}); on the fit sequences the latency is "
        f"{_rs(a, 'second', 'robmot:confirm_latency_frames', seeds, 1, 'fit')}, so about "
        f"{val_slower:.1f} of the frames are the real SECOND confirming more slowly on val "
        "than on the sequences it was fitted on, which no fit on those sequences can give. "
        "Yet the model misses on the fit sequences too (ΔHOTA "
        f"{_d(a, 'second', 'fit', 'robmot', 'HOTA', seeds)[2]:+.2f}, ΔMOTA "
        f"{_d(a, 'second', 'fit', 'robmot', 'MOTA', seeds)[2]:+.2f} there). "
        "The statistics that feed the validity rule per label "
        f"match: validity latency median {rs('second', 'validity_latency.median', 1)}, mean "
        f"{rs('second', 'validity_latency.mean', 1)}, label tracks never passing α_legit "
        f"{rs('second', 'validity_latency.never_share', 3)}, true positives below 1 "
        f"{rs('second', 'tp_below_1', 3)}, recall 0–40 m "
        f"{rs('second', 'recall_by_range.0', 3)}. What differs is *which* boxes score low: "
        f"SECOND's box after a miss scores below 1 (so adds less than its gap's d/s' penalty) "
        f"{rs('second', 'after_miss_below_1', 3)}, and the share of its score variance "
        f"between cars (a car that scores low all its life) is "
        f"{rs('second', 'score_between_share', 3)}. With α_legit 10 and median true-positive "
        "score 1.7 a track needs about six unbroken boxes. The likely mechanism (a "
        "hypothesis: the tracker's own restarts per label track were not measured here): "
        "the real detector's hard cars stay hard, and a low-scoring box after a gap costs "
        "an unconfirmed track more than it adds, so such tracks die and are reborn with "
        "their certainty reset before they confirm; the replay spreads the low scores over "
        "more cars and confirms them sooner. The per-label validity latency lets one track "
        "hold every box and so cannot see restarts.",
        f"- **CasA `robmot`** (ΔHOTA {dd('casa', 'robmot', 'HOTA'):+.2f} [−2.55]) — "
        f"*explained*: in-sample the gap is −0.97 ± 1.15 (the certificate), the rest is val "
        f"unlike the fit sequences (the real CasA's recall 0–40 m is 0.996 on val and 0.992 "
        f"on the fit sequences; real | replay on val here "
        f"{rs('casa', 'recall_by_range.0', 3)}). What the model adds is "
        f"interruptions: miss runs per 100 tracked label boxes "
        f"{rs('casa', 'miss_runs_per_100')}, shorter ones in the replay (share of "
        f"misses in runs of 3+ frames {rs('casa', 'miss_long_share', 3)}), and each one "
        f"before confirmation costs the online tracker: validity latency mean "
        f"{rs('casa', 'validity_latency.mean', 1)} frames, FN {rs('casa', 'robmot:FN', 0)}, "
        f"ΔAssA {dd('casa', 'robmot', 'AssA'):+.2f}, ΔDetA {dd('casa', 'robmot', 'DetA'):+.2f}.",
        f"- **SECOND `robmot-code` MOTA** (ΔMOTA {dd('second', 'robmot-code', 'MOTA'):+.2f} "
        f"[+3.06]) — *explained*: false positives {rs('second', 'robmot-code:FP', 0)} and "
        f"false negatives {rs('second', 'robmot-code:FN', 0)}; most of the MOTA gap is the "
        f"missing false tracks. `robmot-code` scores s' = max(s, 1), so any run of about "
        f"α_legit = 10 false boxes confirms whatever its score: the long false-box runs (11+ "
        f"frames, a frame) are {long_runs} — the replay draws about half of them on every "
        f"detector, and `robmot-code`'s FP are {fp_code} (on the fit "
        f"sequences: {fp_fit}: the model's miss for PointRCNN, PV-RCNN and SECOND, val's for "
        "CasA). SECOND's replayed false boxes score above 0 more often than the real ones "
        f"(a frame: {rs('second', 'false_per_frame_pos', 3)}): it is the runs' length, not "
        "their scores. This is the candidate \"false tracks from unlabelled objects\". A "
        "hypothesis, not measured here: the ghost classes' length histograms are fitted on "
        "the real runs, but a drawn run is broken again by its own missed inner frames (gaps "
        "over max_gap) and by leaving the view, so fewer long runs survive re-linking.",
        "- **The code-choices effect overstated by 1.1–1.3 points** (CasA, PointRCNN, "
        "PV-RCNN) — *explained*: it is Δ`robmot` − Δ`robmot-code` (the table above), the online "
        "arm's level miss; the retrospective output gets back a track's frames before "
        "confirmation and its s' = max(s, 1) makes a gap cost at most d, so interruptions "
        f"cost `robmot` more. Miss runs per 100 tracked label boxes: {runs}; share of misses "
        f"in runs of 3+ frames: {long3} (the replay interrupts a tracked car more often on "
        "every detector: the fast part of the detection latent's persistence; "
        "[sim_to_real_gap.md](../../docs/sim_to_real_gap.md) section 4). "
        f"The replay also under-produces the real coupling of score and miss — boxes after a "
        f"miss scoring < 1: {after} — and the per-car score level (score variance between "
        f"tracks: {between}). SECOND's effect is understated instead (its `robmot` arm is "
        "over-scored, the first item).",
    ]
    off = [d for d in OFF_DETECTORS if all(arm_key(d, OFF, None, k) in a
                                           for k in (None, *range(seeds)))]
    if off:
        parts, worst = [], 0.0
        for d in off:
            on = _d(a, d, "val", "robmot", "HOTA", seeds)
            of = _d(a, d, OFF, "robmot-no-validity", "HOTA", seeds)
            worst = max(worst, abs(of[2]))
            parts.append(f"{DETECTOR_NAMES[d]}: validity {on[0] - of[0]:+.2f} | "
                         f"{on[1] - of[1]:+.2f}, Δ`robmot` {on[2]:+.2f}, "
                         f"Δ`robmot-no-validity` {of[2]:+.2f}")
        out.append("- **The validity effects of SECOND and PointRCNN** (issue: PointRCNN "
                   "+4.74 | +3.31, SECOND −14.77 | −11.08) — *explained*: " + "; ".join(parts) +
                   f". The tracker without the validity is replayed within {worst:.2f} HOTA "
                   "points, so the effect's miss is mostly the `robmot` arm's level miss: "
                   "SECOND's replay "
                   "confirms sooner (first item), PointRCNN's is interrupted more (the "
                   "code-choices item).")
    return out


def _gap(arms, det, seeds) -> float:
    r, m = _st(arms, det, "robmot:confirm_latency_frames", seeds)
    return r - m


def write_report(arms: dict, detectors, choices, seeds: int, out: Path, command: str) -> Path:
    """out/README.md (a published report folder, replaced whole: sim.io.outdir)."""
    rows = loo_table(arms, detectors, choices, seeds)
    names = lambda d: DETECTOR_NAMES.get(d, d)  # noqa: E731
    lines = ["# Sim-to-real: does the fitted detector model generalise?", "",
             f"Regenerate: `{command}` (each arm is cached in the work folder; the "
             f"{len(arms)} arms took {_minutes(arms)} minutes, summed over arms, 2 at a time on "
             f"2 shared cores). Seeds 0–{seeds - 1} of the replays; every number is "
             "deterministic for them. Issue 25, items 3 and 4; the "
             "level certificate is [reports/sim_to_real](../sim_to_real/README.md).", "",
             "## Leave-one-detector-out", "",
             "Each design choice below was made while looking at the four vendored detectors. "
             "For each held-out detector the choice is decided by the other three only, on "
             "their own fit sequences (train-minus-val): the replays of those sequences with "
             "each setting against the real files, loss = mean over the three detectors and "
             "both tracker variants of |ΔHOTA| + |ΔMOTA| (sim − real, mean over seeds; the "
             "alternative is taken only when its loss is lower). The held-out detector is then "
             "judged on val with the chosen setting and with the shipped one. Nothing is fitted "
             "on val and no decision reads a val score; the alternative's own val numbers are "
             "shown beside it to tell whether the decision was right.", "",
             "| choice | shipped | alternative | statistic it targets |", "|---|---|---|---|"]
    for c in choices:
        what, ship, alt, (_, _, st) = CHOICES[c]
        lines.append(f"| `{c}`: {what} | {ship} | {alt} | {st} |")
    lines += ["", "Val, sim − real, `robmot` ΔHOTA / ΔMOTA / `robmot-code` ΔHOTA / ΔMOTA "
              "(points); the loss on the other three detectors' fit sequences, shipped / "
              "alternative; the targeted statistic real / shipped / alternative:", "",
              "| choice | held out | loss (3 others, fit seqs) shipped / alt | chosen | "
              "val Δ shipped | val Δ alternative | val Δ chosen | statistic real / shipped / "
              "alt |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(
            f"| `{r['choice']}` | {names(r['held_out'])} | {r['loss_shipped']:.2f} / "
            f"{r['loss_alt']:.2f} | {'alternative' if r['chosen'] else 'shipped'} | "
            f"{_cells(r['val_shipped'])} | {_cells(r['val_alt'])} | {_cells(r['val_chosen'])} | "
            f"{_n(r['stat_real'])} / {_n(r['stat_shipped'])} / {_n(r['stat_alt'])} |")
    lines += ["", _verdict(rows, choices, detectors), ""]
    lines += misses_section(arms, detectors, seeds)
    lines += [""] + effects_section(arms, detectors, seeds)
    if tuple(detectors) == DETECTORS:
        lines += [""] + explanations(arms, seeds)
    with staged(Path(out), REPORT, "--out") as tmp:
        write_atomic(tmp / "README.md", "\n".join(lines) + "\n")
    return Path(out) / "README.md"


def _verdict(rows, choices, detectors) -> str:
    parts = []
    for c in choices:
        rs = [r for r in rows if r["choice"] == c]
        n_alt = sum(1 for r in rs if r["chosen"])
        gain = [loss(r["val_chosen"]) - loss(r["val_shipped"]) for r in rs]
        better_alt = sum(1 for r in rs if loss(r["val_alt"]) < loss(r["val_shipped"]))
        parts.append(f"`{c}`: the alternative chosen for {n_alt} of {len(rs)} held-out "
                     f"detectors; the chosen setting changes the held-out val loss by "
                     f"{np.mean(gain):+.2f} on average; on val the alternative would have been "
                     f"better for {better_alt} of {len(rs)}; "
                     + ("**the table supports the alternative**." if 2 * n_alt > len(rs) and
                        np.mean(gain) < 0 else "the shipped setting stays."))
    return ("Summary (val loss = mean over variants of |ΔHOTA| + |ΔMOTA|): " + " ".join(parts) +
            " With two seeds a loss difference of a few tenths is inside the seeds' spread (one "
            "replay's HOTA moves by up to 3 points with the seed: the per-seed ranges below), "
            "so a decision between settings that close is a coin toss, and so is the val "
            "comparison beside it.")


def _minutes(arms: dict) -> int:
    return max(1, round(sum(a.get("seconds", 0.0) for a in arms.values()) / 60))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m sim.experiments.generalisation",
                                 description=__doc__.split("\n\n")[0])
    ap.add_argument("--seeds", type=int, default=2, help="replay seeds per arm (default 2)")
    ap.add_argument("--work", default="out/generalisation",
                    help="work folder: cached arms, alternative profiles (default %(default)s)")
    ap.add_argument("--out", default=OUT,
                    help="the published report folder written (README.md; default "
                         "%(default)s)")
    ap.add_argument("--choices", default=",".join(CHOICES),
                    help=f"comma-separated, of {', '.join(CHOICES)} (default all)")
    ap.add_argument("--workers", type=int, default=2, help="worker processes (default 2)")
    a = ap.parse_args(argv)
    choices = tuple(c for c in a.choices.split(",") if c)
    bad = [c for c in choices if c not in CHOICES]
    if bad:
        ap.error(f"--choices: unknown {bad[0]!r} (one of {', '.join(CHOICES)})")
    if a.seeds < 1 or a.workers < 1:
        ap.error("--seeds and --workers: expected at least 1")
    check_target(Path(a.out), REPORT, "--out")      # before any work
    arms = run(DETECTORS, choices, a.seeds, a.work, a.workers)
    cmd = "python -m sim.experiments.generalisation" + \
        (f" --seeds {a.seeds}" if a.seeds != 2 else "") + \
        (f" --choices {','.join(choices)}" if choices != tuple(CHOICES) else "")
    print(write_report(arms, DETECTORS, choices, a.seeds, Path(a.out), cmd))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
