"""The simulated detector against the real one, on KITTI val: the testbed's calibration.

    results = validate(detectors=("casa", "pointrcnn", "pvrcnn", "second"), seeds=5)

For each detector, its profile (fitted on train-minus-val: validating on what a profile was
fitted on is refused) replays every val sequence the real detector has files for (`kitti`
source, `view: source`, height-aware occlusion, hidden labelled boxes detectable), once per
seed; the replayed detections are written as KITTI files with projected 2D boxes and then go
through exactly what the real files go through:

- `robmot track` (`track_folder`) with the detector's appendix preset as `robmot` and as
  `robmot-code` (its writing: projected boxes, the C++'s output rule), scored by `robmot eval`
  (`KittiEvaluation`: TrackEval Kitti2DBox, Car): HOTA, MOTA, IDSW, MT and the rest;
- the detector statistics of `robmot fit-profile` (`sim.eval.fit_profile.collect`, the same
  matching): recall per range bin and per KITTI occlusion level, true- and false-box score
  quantiles, false boxes a frame, the false-box run-length histogram, D_t.

Simulated numbers are the mean over seeds with a 95 % interval (Student t). Targets (issue 14):
|ΔHOTA| ≤ 2 and |ΔMOTA| ≤ 3 points per detector and variant, recall per range bin within 0.05.
`visibility_table` compares the sensor's geometric visibility with KITTI's `occluded` and
`truncated` labels over the training labels.
"""
from __future__ import annotations

import contextlib
import math
import shutil
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from sim.errors import UserError

VARIANTS = ("robmot", "robmot-code")
METRICS = ("HOTA", "MOTA", "IDSW", "MT", "DetA", "AssA", "LocA", "FP", "FN")
RECALL_BINS = ((0.0, 40.0), (40.0, 60.0), (60.0, math.inf))   # [m], the bins
RUN_LENGTH_BINS = ((1, 1), (2, 2), (3, 4), (5, 10), (11, 30), (31, 10 ** 9))   # [frames]
TARGETS = {"HOTA": 2.0, "MOTA": 3.0, "recall": 0.05}          # points, points, fraction


@dataclass
class Arm:
    """One detector's side (real, or one simulated seed): tracker scores and statistics."""

    scores: dict = field(default_factory=dict)       # variant -> {metric: value}
    stats: dict = field(default_factory=dict)        # statistic -> value (list or number)


# ----------------------------------------------------------------------------------------
# statistics of a detections folder (the fit's own matching)

def detector_stats(det_dir, sequences, labels=None, calib=None, link_gate: float = 1.5,
                   max_gap: int = 2) -> dict:
    from sim.fit.false_boxes import link_runs
    from sim.fit.observations import DONTCARE, FALSE, TRUE, collect
    from sim.io import vendored

    obs = collect(labels or vendored.LABELS, det_dir, calib or vendored.CALIB, sequences)
    car = obs.l_kind == "Car"
    hit = obs.l_det >= 0
    out = {"frames": int(obs.frames)}
    out["recall_by_range"] = [_rate(hit[car & (obs.l_r >= lo) & (obs.l_r < hi)])
                              for lo, hi in RECALL_BINS]
    out["recall_by_occlusion"] = [_rate(hit[car & (obs.l_occ == k)]) for k in range(4)]
    tp = obs.d_class == TRUE
    fb = obs.d_class == FALSE
    out["true_score_q"] = _q(obs.d_score[tp])
    out["false_score_q"] = _q(obs.d_score[fb])
    n = max(obs.frames, 1)
    out["false_per_frame"] = float(fb.sum() / n)
    out["false_per_frame_pos"] = float((fb & (obs.d_score > 0)).sum() / n)
    out["dontcare_per_frame"] = float((obs.d_class == DONTCARE).sum() / n)
    idx = np.flatnonzero(fb)
    run = link_runs(obs.d_seq[idx], obs.d_frame[idx], obs.d_xyz[idx, :2], link_gate, max_gap)
    length = np.zeros(0, np.int64)
    if run.size:
        first = np.full(run.max() + 1, np.iinfo(np.int64).max)
        last = np.full(run.max() + 1, -1)
        np.minimum.at(first, run, obs.d_frame[idx])
        np.maximum.at(last, run, obs.d_frame[idx])
        length = last - first + 1
    out["run_lengths"] = [float(np.mean((length >= a) & (length <= b))) if length.size else 0.0
                          for a, b in RUN_LENGTH_BINS]
    out["runs_per_frame"] = float(length.size / n)
    d = np.flatnonzero(tp)
    res = obs.d_xyz[d, :2] - obs.l_xyz[obs.d_label[d], :2]
    out["dt_var"] = [float(v) for v in res.var(axis=0)] if d.size else [None, None]
    return out


def _rate(x) -> float | None:
    return float(np.mean(x)) if np.size(x) else None


def _q(x) -> list:
    x = np.asarray(x, float)
    return [float(v) for v in np.quantile(x, [0.1, 0.5, 0.9])] if x.size else [None] * 3


# ----------------------------------------------------------------------------------------
# tracking and scoring, as for a real detector's files

def track_and_score(det_dir, detector: str, sequences, work: Path, evaluation) -> dict:
    from robmot.config import VARIANTS as TRACKER_VARIANTS
    from robmot.config import preset

    from sim.kitti.track import CODE_WRITING, Writing, track_folder
    from sim.io import vendored

    out = {}
    for variant in VARIANTS:
        cfg = preset(detector, **TRACKER_VARIANTS[variant])
        writing = CODE_WRITING if variant == "robmot-code" else Writing()
        tracks = work / variant
        if tracks.exists():
            shutil.rmtree(tracks)
        track_folder(det_dir, tracks, cfg, vendored.CALIB, None, writing, sequences=sequences)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")     # a sequence without rows is scored as empty
            res = evaluation.evaluate(tracks, by_range=False)
        s, m = res.combined.summary, res.combined.measures
        out[variant] = {k: float(s[k]) for k in METRICS}
        out[variant]["confirm_latency_frames"] = m["confirm_latency_frames"]
    return out


def replay_folder(profile: str, sequences, seed: int, out: Path) -> Path:
    """Replay `sequences` through a profile (the kitti_replay scenario) into KITTI files: the
    detections in `out`, the truth each replay is scored against in `out/labels` (the label
    files, with a DontCare row over each head-start box the labels cover: sim/replay.py)."""
    from sim.replay import replay_of
    from sim.io.run_folder import write_detections
    from sim.runner import all_occluders, load_scenario_truth, make_sensor
    from sim.scenario import load_scenario

    if out.exists():
        shutil.rmtree(out)
    (out / "meta").mkdir(parents=True)
    (out / "labels").mkdir()
    for seq in sequences:
        sc = load_scenario("kitti_replay", [f"source.sequence={seq}", f"noise.profile={profile}",
                                            f"seed={seed}"])
        truth = load_scenario_truth(sc)
        sensor = make_sensor(sc, all_occluders(sc, truth))
        frames = [sensor.observe(tf) for tf in truth.frames]
        replay = replay_of(sc)
        write_detections(out / f"{seq}.txt", out / "meta" / f"{seq}.txt", frames, replay)
        replay.write_truth(out / "labels" / f"{seq}.txt")
    return out


# ----------------------------------------------------------------------------------------
# the validation

def _job(args) -> tuple:
    """One arm: (detector, name, Arm). name: "real", "seed<k>", "real-fit" or "sim-fit<k>"."""
    det, name, profile, seqs, work = args
    from sim.eval.kitti import KittiEvaluation
    from sim.io import vendored

    if name.startswith("real"):
        folder, labels = vendored.detections(det), None
    else:
        seed = int(name[7:]) if name.startswith("sim-fit") else int(name[4:])
        folder = replay_folder(profile, seqs, seed, work / det / name / "det")
        labels = folder / "labels"              # the replay's truth, as it was written
    with KittiEvaluation(labels, ",".join(seqs), None) as ev:
        arm = Arm(track_and_score(folder, det, seqs, work / det / name, ev),
                  detector_stats(folder, seqs, labels=labels))
    return det, name, arm


def validate(detectors=("casa", "pointrcnn", "pvrcnn", "second"), seeds: int = 5,
             profiles=None, work="out/sim_to_real", split: str = "val", sequences=None,
             in_sample: bool = True, workers: int | None = None, progress=None) -> dict:
    """Real vs replayed, per detector: {"detectors": {det: {"real": Arm, "sim": [Arm per
    seed], "real_fit": Arm and "sim_fit": [Arm per seed] on the profile's own fit sequences
    (in-sample: as many seeds as on val), ...}}}."""
    from sim.base.paths import REPO_ROOT
    from sim.eval.splits import label_sequences, resolve_split
    from sim.io import vendored
    from sim.pool import worker_pool
    from sim.sensor.fitted import read_profile

    profiles = Path(profiles) if profiles is not None else REPO_ROOT / "data" / "profiles"
    work = Path(work)
    val = resolve_split(split, list(label_sequences(vendored.LABELS)), str(vendored.LABELS))
    results = {"split": split, "seeds": seeds, "detectors": {}}
    jobs, t0 = [], time.perf_counter()
    for det in detectors:
        path = profiles / f"{det}.yaml"
        prof = read_profile(path)
        fit_seqs = list(prof.source.get("sequences", []))
        seen = set(fit_seqs) & set(val)
        if seen:
            raise UserError(f"{path}: fitted on {', '.join(sorted(seen))}, which the validation "
                            f"split {split} holds: never validate on what a profile was fitted on")
        have = [s for s in (sequences or val) if _has(vendored.detections(det), s)]
        if not have:
            raise UserError(f"{vendored.detections(det)}: no detections for the {split} sequences")
        results["detectors"][det] = {
            "sequences": have, "fit_sequences": fit_seqs,
            "profile": str(path.relative_to(REPO_ROOT)) if path.is_relative_to(REPO_ROOT)
            else path.name, "profile_source": prof.source, "sim": [None] * seeds,
            "head_start": prof.head_start is not None}
        jobs += [(det, "real", str(path), have, work)]
        jobs += [(det, f"seed{k}", str(path), have, work) for k in range(seeds)]
        if in_sample and fit_seqs:
            fit_have = [s for s in fit_seqs if _has(vendored.detections(det), s)]
            results["detectors"][det]["sim_fit"] = [None] * seeds
            jobs += [(det, "real-fit", str(path), fit_have, work)]
            jobs += [(det, f"sim-fit{k}", str(path), fit_have, work) for k in range(seeds)]
    from sim.io.outdir import SIM_TO_REAL_WORK, adopt_hint, claim_folder

    # the work folder is rewritten piece by piece: only a folder it marked, or a new one
    claim_folder(work, SIM_TO_REAL_WORK, "--work", hint=adopt_hint(SIM_TO_REAL_WORK))
    n = workers or 2
    with contextlib.ExitStack() as stack:      # a pool only for n > 1
        runner = map if n <= 1 else stack.enter_context(worker_pool(n)).map
        for det, name, arm in runner(_job, jobs):
            entry = results["detectors"][det]
            if name.startswith("seed"):
                entry["sim"][int(name[4:])] = arm
            elif name.startswith("sim-fit"):
                entry["sim_fit"][int(name[7:])] = arm
            else:
                entry[name.replace("-", "_")] = arm
            if progress:
                progress(f"{det:9s} {name:8s} HOTA {100 * arm.scores['robmot']['HOTA']:.2f} / "
                         f"{100 * arm.scores['robmot-code']['HOTA']:.2f}  "
                         f"({time.perf_counter() - t0:.0f} s)")
    results["seconds"] = time.perf_counter() - t0
    return results


def _has(folder: Path, seq: str) -> bool:
    return any((folder / f"{seq}{e}").exists() for e in (".txt", ".txt.gz"))


def mean_ci(values) -> tuple[float, float]:
    """(mean, half-width of the 95 % interval) of a sample (Student t)."""
    from scipy.stats import t

    v = np.asarray([x for x in values if x is not None], float)
    if v.size == 0:
        return float("nan"), float("nan")
    if v.size == 1:
        return float(v[0]), 0.0
    return float(v.mean()), float(t.ppf(0.975, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size))


def verdicts(entry: dict) -> dict:
    """Targets met or missed for one detector: {(variant, metric): (real, mean, ci, ok)}."""
    out = {}
    for variant in VARIANTS:
        for metric in ("HOTA", "MOTA"):
            real = 100 * entry["real"].scores[variant][metric]
            m, ci = mean_ci([100 * a.scores[variant][metric] for a in entry["sim"]])
            out[(variant, metric)] = (real, m, ci, abs(m - real) <= TARGETS[metric])
    for b, (lo, hi) in enumerate(RECALL_BINS):
        real = entry["real"].stats["recall_by_range"][b]
        m, ci = mean_ci([a.stats["recall_by_range"][b] for a in entry["sim"]])
        out[("recall", b)] = (real, m, ci, real is not None and abs(m - real) <= TARGETS["recall"])
    return out


# ----------------------------------------------------------------------------------------
# the sensor's visibility against KITTI's occlusion and truncation labels

OCC_EDGES = (0.0, 1e-9, 0.25, 0.5, 0.8, 0.95)        # visible-fraction bins (0 alone first)


def visibility_table(sequences=None) -> dict:
    """Counts of label vehicles per visible-fraction bin (BEV and with heights) and KITTI
    `occluded` level, and per in-FOV-fraction bin and `truncated` level; with the share of
    KITTI's fully visible (occluded 0) boxes each model calls hidden."""
    from sim.eval.splits import TRAINING
    from sim.frames import N_VEHICLE_KINDS
    from sim.sensor.visibility import sensor_frame_visibility
    from sim.truth.kitti import KittiSource
    from sim.io import vendored

    rows = []
    for seq in sequences or TRAINING:
        src = KittiSource(seq, vendored.LABELS, vendored.CALIB, None)
        view = src.sensor_view()
        lab = src.labels
        key = lab.frame.astype(np.int64) * (1 << 32) + lab.track_id
        korder = np.argsort(key, kind="stable")
        for tf in src.frames():
            veh = np.flatnonzero(tf.kind < N_VEHICLE_KINDS)
            if veh.size == 0:
                continue
            args = (tf.xyz, tf.lwh, tf.yaw, tf.ego_pose, np.zeros((0, 4)), 1440, view["fov_deg"],
                    view["fov_centre_deg"])
            _, _, _, v_bev, fov = sensor_frame_visibility(*args, False)
            _, _, _, v_h, _ = sensor_frame_visibility(*args, True)
            r = korder[np.searchsorted(key[korder], tf.frame * (1 << 32) + tf.ids[veh])]
            rows.append(np.column_stack([v_bev[veh], v_h[veh], fov[veh], lab.occluded[r],
                                         lab.truncated[r]]))
    a = np.concatenate(rows)
    bins = lambda x, e: np.clip(np.searchsorted(e, x, side="right") - 1, 0, len(e) - 1)  # noqa: E731
    out = {"edges": list(OCC_EDGES), "boxes": int(a.shape[0])}
    for name, col in (("bev", 0), ("height", 1)):
        b = bins(a[:, col], OCC_EDGES)
        out[name] = [[int(np.sum((b == i) & (a[:, 3] == k))) for k in range(4)]
                     for i in range(len(OCC_EDGES))]
        out[f"{name}_spearman"] = float(_spearman(a[:, col], -a[:, 3]))
        out[f"{name}_visible_called_hidden"] = float(np.mean(a[a[:, 3] == 0, col] <= 0))
    b = bins(a[:, 2], OCC_EDGES)
    out["fov"] = [[int(np.sum((b == i) & (a[:, 4] == k))) for k in range(3)]
                  for i in range(len(OCC_EDGES))]
    return out


def _spearman(x, y) -> float:
    from scipy.stats import spearmanr

    return spearmanr(x, y).correlation
