"""The simulated detector against the real one, on KITTI val: the testbed's calibration
(`robmot sim-to-real` -> reports/sim_to_real).

    results = run(detectors=("casa", "pointrcnn", "pvrcnn", "second"), seeds=5)
    write_report(results, "reports/sim_to_real", "robmot sim-to-real",
                 visibility=visibility_table())

For each detector, its profile (fitted on train-minus-val: validating on what a profile was
fitted on is refused) replays every val sequence the real detector has files for (`kitti`
source, `view: source`, height-aware occlusion, hidden labelled boxes detectable), once per
seed; the replayed detections are written as KITTI files with projected 2D boxes and then go
through exactly what the real files go through:

- `robmot track` (`track_folder`) with the detector's appendix preset as `robmot` and as
  `robmot-code` (its writing: projected boxes, the C++'s output rule), scored by `robmot eval`
  (`KittiEvaluation`: TrackEval Kitti2DBox, Car): HOTA, MOTA, IDSW, MT and the rest;
- the detector statistics of `robmot fit-profile` (`sim.fit.observations.collect`, the same
  matching): recall per range bin and per KITTI occlusion level, true- and false-box score
  quantiles, false boxes a frame, the false-box run-length histogram, D_t.

Simulated numbers are the mean over seeds with a 95 % interval (Student t). Targets (issue 14):
|ΔHOTA| ≤ 2 and |ΔMOTA| ≤ 3 points per detector and variant, recall per range bin within 0.05.
`visibility_table` compares the sensor's geometric visibility with KITTI's `occluded` and
`truncated` labels over the training labels.
"""
from __future__ import annotations

import contextlib
import json
import math
import shutil
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.stats import spearmanr
from scipy.stats import t as student_t

from robmot.config import PRESETS, preset
from robmot.config import VARIANTS as TRACKER_VARIANTS
from sim.base.detectors import DETECTOR_NAMES, DETECTORS
from sim.base.errors import UserError
from sim.base.frames import N_VEHICLE_KINDS
from sim.base.paths import REPO_ROOT
from sim.base.pool import worker_pool
from sim.fit.false_boxes import link_runs
from sim.fit.observations import DONTCARE, FALSE, TRUE, collect
from sim.io import vendored
from sim.io.files import write_atomic
from sim.io.outdir import REPORT, SIM_TO_REAL_WORK, adopt_hint, claim_folder, staged
from sim.kitti.evaluate import KittiEvaluation
from sim.kitti.splits import TRAINING, label_sequences, resolve_split
from sim.kitti.track import track_folder, tracker_writing
from sim.metrics.units import UNITS, current, in_percent, to_percent
from sim.run.folder import write_detections
from sim.run.replay import replay_of
from sim.run.runner import all_occluders, load_scenario_truth, make_sensor
from sim.run.scenario import load_scenario
from sim.sensor.fitted import read_profile, write_profile
from sim.sensor.visibility import sensor_frame_visibility
from sim.trackers.preset_file import read_preset_file
from sim.truth.kitti import KittiSource

VARIANTS = ("robmot", "robmot-code")
METRICS = ("HOTA", "MOTA", "IDSW", "MT", "DetA", "AssA", "LocA", "FP", "FN")
RECALL_BINS = ((0.0, 40.0), (40.0, 60.0), (60.0, math.inf))   # [m], the bins
RUN_LENGTH_BINS = ((1, 1), (2, 2), (3, 4), (5, 10), (11, 30), (31, 10 ** 9))   # [frames]
TARGETS = {"HOTA": 2.0, "MOTA": 3.0, "recall": 0.05}          # points, points, fraction
# the effect certificate: every arm is also tracked with the two variants' D_t and validity
# switched off and by the peers, each with its own configuration for the detector
ABLATIONS = {"robmot-no-dt": ("robmot", {"use_dt_noise": False}),
             "robmot-no-validity": ("robmot", {"use_validity": False}),
             "robmot-code-no-dt": ("robmot-code", {"use_dt_noise": False}),
             "robmot-code-no-validity": ("robmot-code", {"use_validity": False})}
PEERS = ("castrack", "ab3dmot")
EFFECT_TRACKERS = VARIANTS + tuple(ABLATIONS) + PEERS
# key, how the report names it, the tracker "on", the tracker "off": effect = HOTA(on) − HOTA(off)
EFFECTS = (("dt_robmot", "D_t (`robmot`)", "robmot", "robmot-no-dt"),
           ("validity_robmot", "validity (`robmot`)", "robmot", "robmot-no-validity"),
           ("dt_code", "D_t (`robmot-code`)", "robmot-code", "robmot-code-no-dt"),
           ("validity_code", "validity (`robmot-code`)", "robmot-code", "robmot-code-no-validity"),
           ("code_choices", "code choices (`robmot-code` − `robmot`)", "robmot-code", "robmot"),
           ("vs_castrack", "`robmot` − `castrack`", "robmot", "castrack"),
           ("vs_ab3dmot", "`robmot` − `ab3dmot`", "robmot", "ab3dmot"))
EFFECT_TARGET = 1.0      # |real − replays' mean| [HOTA points]
EFFECT_SIGN = 0.5        # where |real| reaches this, the replays' mean must have its sign
DEFAULT_PRESET = "casa"  # a new detector's tracker preset unless --preset names one


@dataclass(frozen=True)
class Detector:
    """One detector of a certificate: its name, its real KITTI files, the tracker preset (a
    RobMOT preset name or a preset file) and its profile (None: fitted on train-minus-val by
    validate, as `robmot fit-profile` fits)."""

    name: str
    detections: str
    preset: str = DEFAULT_PRESET
    profile: str | None = None
    vendored: bool = False


def vendored_detector(name: str, profiles=None) -> Detector:
    """A detector with files in data/kitti/detections, its preset and its profile by name."""
    profiles = Path(profiles) if profiles is not None else REPO_ROOT / "data" / "profiles"
    return Detector(name, str(vendored.detections(name)), name, str(profiles / f"{name}.yaml"),
                    vendored=True)


@dataclass
class Arm:
    """One detector's side (real, or one simulated seed): tracker scores and statistics."""

    scores: dict = field(default_factory=dict)       # variant -> {metric: value}, rates in %
    stats: dict = field(default_factory=dict)        # statistic -> value (list or number)


# ----------------------------------------------------------------------------------------
# statistics of a detections folder (the fit's own matching)

def detector_stats(det_dir, sequences, labels=None, calib=None, link_gate: float = 1.5,
                   max_gap: int = 2) -> dict:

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

def track_and_score(det_dir, detector: str, sequences, work: Path, evaluation,
                    trackers=VARIANTS, tracker_preset: str | None = None, calib=None) -> dict:
    """Track a detections folder with every tracker of `trackers` (VARIANTS, ABLATIONS,
    PEERS) as `robmot track` does, score each with `evaluation`: {tracker: {metric: value}}
    (HOTA, MOTA, DetA, AssA, LocA in percent: sim.metrics.units).
    RobMOT's variants start from `tracker_preset` (a preset name or file; default the
    detector's name), the peers from their own configuration for it (peer_preset)."""
    base = robmot_base(tracker_preset or detector)
    calib = calib if calib is not None else vendored.CALIB
    out = {}
    for name in trackers:
        tracks = work / name
        if tracks.exists():
            shutil.rmtree(tracks)
        if name in PEERS:
            track_folder(det_dir, tracks, None, calib, None, tracker_writing(name),
                         sequences=sequences,
                         tracker=(name, {}, {"dt": 0.1, "preset": peer_preset(
                             name, tracker_preset or detector)}))
        else:
            variant, extra = ABLATIONS.get(name, (name, {}))
            cfg = base.replace(**TRACKER_VARIANTS[variant], **extra)
            track_folder(det_dir, tracks, cfg, calib, None, tracker_writing(variant),
                         sequences=sequences)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")     # a sequence without rows is scored as empty
            res = evaluation.evaluate(tracks, by_range=False)
        s, m = res.combined.summary, res.combined.measures
        out[name] = in_percent({k: float(s[k]) for k in METRICS})     # rates in percent
        out[name]["confirm_latency_frames"] = m["confirm_latency_frames"]
    return out


def robmot_base(tracker_preset: str):
    """RobMOT's configuration of a preset name (robmot.config.PRESETS) or a preset file."""
    if tracker_preset in PRESETS:
        return preset(tracker_preset)

    return read_preset_file(tracker_preset).config


def peer_preset(peer: str, tracker_preset: str) -> str:
    """The peer's own configuration for a detector: the one it ships for the preset's
    detector (a preset file: its base preset), else DEFAULT_PRESET's (CasA's; AB3DMOT has one
    KITTI configuration for every detector)."""
    name = tracker_preset
    if name not in PRESETS:
        name = read_preset_file(tracker_preset).preset
    if peer == "castrack":
        from sim.trackers.castrack import CONFIGS  # start-up: loads sim.trackers.castrack
    else:
        from sim.trackers.ab3dmot import PRESETS as CONFIGS  # start-up: loads sim.trackers.ab3dmot
    return name if name in CONFIGS else DEFAULT_PRESET


def replay_folder(profile: str, sequences, seed: int, out: Path, labels=None,
                  calib=None) -> Path:
    """Replay `sequences` through a profile (the kitti_replay scenario) into KITTI files: the
    detections in `out`, the truth each replay is scored against in `out/labels` (the label
    files, with a DontCare row over each head-start box the labels cover: sim/run/replay.py).
    `labels`, `calib`: the KITTI folders the truth comes from (default the vendored ones)."""
    if out.exists():
        shutil.rmtree(out)
    (out / "meta").mkdir(parents=True)
    (out / "labels").mkdir()
    for seq in sequences:
        sets = [f"source.sequence={seq}", f"noise.profile={profile}", f"seed={seed}"]
        sets += [f"source.labels={labels}"] if labels is not None else []
        sets += [f"source.calib={calib}"] if calib is not None else []
        sc = load_scenario("kitti_replay", sets)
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
    det, name, profile, seqs, work, labels, calib, trackers = args

    if name.startswith("real"):
        folder, truth = Path(det.detections), labels
    else:
        seed = int(name[7:]) if name.startswith("sim-fit") else int(name[4:])
        folder = replay_folder(profile, seqs, seed, work / det.name / name / "det", labels,
                               calib)
        truth = folder / "labels"              # the replay's truth, as it was written
    with KittiEvaluation(truth, ",".join(seqs), calib) as ev:
        arm = Arm(track_and_score(folder, det.name, seqs, work / det.name / name, ev, trackers,
                                  det.preset, calib),
                  detector_stats(folder, seqs, labels=truth, calib=calib))
    return det.name, name, arm


def _shown(path) -> str:
    """A path as a committed report may show it: relative to the repository, else its name."""
    p = Path(path)
    try:
        return str(p.resolve().relative_to(REPO_ROOT.resolve()))
    except ValueError:
        return p.name


def validate(detectors=DETECTORS, seeds: int = 5,
             profiles=None, work="out/sim_to_real", split: str = "val", sequences=None,
             in_sample: bool = True, workers: int | None = None, progress=None,
             labels=None, calib=None, effects: bool = True) -> dict:
    """Real vs replayed, per detector: {"detectors": {det: {"real": Arm, "sim": [Arm per
    seed], "real_fit": Arm and "sim_fit": [Arm per seed] on the profile's own fit sequences
    (in-sample: as many seeds as on val), ...}}}.

    `detectors`: names with files in data/kitti/detections and a profile in `profiles`, or
    Detector entries (any folder of KITTI files; without a profile, one is fitted on
    train-minus-val into work/<name>/profile.yaml, as `robmot fit-profile` fits it).
    `labels`, `calib`: the KITTI folders (default the vendored ones). `sequences`: a subset of
    the split. `effects`: also track every arm with ABLATIONS and PEERS (the effect
    certificate; the in-sample arms only with VARIANTS)."""
    specs = [d if isinstance(d, Detector) else vendored_detector(d, profiles) for d in detectors]
    names = [d.name for d in specs]
    twice = sorted({n for n in names if names.count(n) > 1})
    if twice:
        raise UserError(f"--detector: {twice[0]!r} given twice")
    work = Path(work)
    labels_dir = Path(labels) if labels is not None else vendored.LABELS
    for folder, flag, what in ((labels_dir, "--labels", "labels"),
                               (Path(calib) if calib is not None else vendored.CALIB, "--calib",
                                "calibration")):
        if not folder.is_dir():
            raise UserError(f"{folder}: {flag}: {what} folder not found")
    val = resolve_split(split, list(label_sequences(labels_dir)), str(labels_dir))
    if sequences is not None:
        off = [s for s in sequences if s not in val]
        if off:
            raise UserError(f"--sequences: {', '.join(off)} not in the {split} split "
                            f"({', '.join(val)})")
    results = {"split": split, "seeds": seeds, "detectors": {},
               "labels": None if labels is None else _shown(labels),
               "calib": None if calib is None else _shown(calib)}
    jobs, t0, to_fit, checked = [], time.perf_counter(), [], []
    for det in specs:
        folder = Path(det.detections)
        if not folder.is_dir():
            raise UserError(f"{folder}: --detector {det.name}: detections folder not found")
        want = list(sequences or val)
        have = [s for s in want if _has(folder, s)]
        if not det.vendored and len(have) < len(want):
            raise UserError(f"{folder}: --detector {det.name}: no detections file for "
                            f"{split} sequence{'s' if len(want) - len(have) > 1 else ''} "
                            f"{', '.join(s for s in want if s not in have)} (give --sequences "
                            "to compare on fewer)")
        if not have:
            raise UserError(f"{folder}: no detections for the {split} sequences")
        if not det.vendored:
            robmot_base(det.preset)          # an unknown preset or a bad file: before any work
        if det.profile is None:
            to_fit.append(det)
        else:
            _check_profile(Path(det.profile), val, split)
        checked.append((det, have))

    # the work folder is rewritten piece by piece: only a folder it marked, or a new one
    claim_folder(work, SIM_TO_REAL_WORK, "--work", hint=adopt_hint(SIM_TO_REAL_WORK))
    fitted = {}
    for det in to_fit:
        fitted[det.name] = _fit(det, labels_dir, calib, work, progress, t0)
    for det, have in checked:
        path = fitted.get(det.name) or Path(det.profile)
        prof = read_profile(path)
        fit_seqs = list(prof.source.get("sequences", []))
        _check_profile(path, val, split, prof)
        results["detectors"][det.name] = {
            "sequences": have, "fit_sequences": fit_seqs,
            "profile": _shown(path), "fitted_here": det.name in fitted,
            "profile_source": prof.source, "sim": [None] * seeds,
            "head_start": prof.head_start is not None,
            "detections": _shown(det.detections), "preset": det.preset if det.preset in PRESETS
            else _shown(det.preset), "vendored": det.vendored}
        trackers = EFFECT_TRACKERS if effects else VARIANTS
        common = (str(path), have, work, labels, calib, trackers)
        jobs += [(det, "real", *common)]
        jobs += [(det, f"seed{k}", *common) for k in range(seeds)]
        if in_sample and fit_seqs:
            fit_have = [s for s in fit_seqs if _has(Path(det.detections), s)]
            results["detectors"][det.name]["sim_fit"] = [None] * seeds
            fit_common = (str(path), fit_have, work, labels, calib, VARIANTS)
            jobs += [(det, "real-fit", *fit_common)]
            jobs += [(det, f"sim-fit{k}", *fit_common) for k in range(seeds)]

    n = workers or 2
    jobs.sort(key=lambda j: -len(j[3]) * len(j[-1]))   # the longest first: the pool ends together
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
                progress(f"{det:9s} {name:8s} HOTA {arm.scores['robmot']['HOTA']:.2f} / "
                         f"{arm.scores['robmot-code']['HOTA']:.2f}  "
                         f"({time.perf_counter() - t0:.0f} s)")
    results["seconds"] = time.perf_counter() - t0
    return results


def _check_profile(path: Path, val, split: str, prof=None) -> None:
    """Refuse a profile fitted on any sequence the validation scores."""
    prof = prof if prof is not None else read_profile(path)
    seen = set(prof.source.get("sequences", [])) & set(val)
    if seen:
        raise UserError(f"{path}: fitted on {', '.join(sorted(seen))}, which the validation "
                        f"split {split} holds: never validate on what a profile was fitted on")


def _fit(det: Detector, labels_dir: Path, calib, work: Path, progress, t0) -> Path:
    """Fit a detector's profile on train-minus-val exactly as `robmot fit-profile` does (its
    head start linked with the detector's tracker preset) into work/<name>/profile.yaml."""
    from sim.fit.profile import fit_profile  # start-up: loads sim.fit.profile

    base = det.preset if det.preset in PRESETS else None
    if base is None:
        base = read_preset_file(det.preset).preset
    command = (f"robmot fit-profile --labels {_shown(labels_dir)} --detections "
               f"{_shown(det.detections)} --name {det.name} --head-start-preset {base}"
               + (f" --calib {_shown(calib)}" if calib is not None else "")
               + f" --out {det.name}.yaml")
    prof, _ = fit_profile(labels_dir, det.detections, calib, "train-minus-val", det.name,
                          command=command, head_start_preset=base)
    out = work / det.name / "profile.yaml"
    out.parent.mkdir(parents=True, exist_ok=True)
    write_profile(out, prof)
    if progress:
        progress(f"{det.name:9s} profile fitted on {len(prof.source['sequences'])} sequences "
                 f"-> {out} ({time.perf_counter() - t0:.0f} s)")
    return out


def _has(folder: Path, seq: str) -> bool:
    return any((folder / f"{seq}{e}").exists() for e in (".txt", ".txt.gz"))


def mean_ci(values) -> tuple[float, float]:
    """(mean, half-width of the 95 % interval) of a sample (Student t)."""
    v = np.asarray([x for x in values if x is not None], float)
    if v.size == 0:
        return float("nan"), float("nan")
    if v.size == 1:
        return float(v[0]), 0.0
    return float(v.mean()), float(
        student_t.ppf(0.975, v.size - 1) * v.std(ddof=1) / math.sqrt(v.size)
    )


def verdicts(entry: dict) -> dict:
    """Targets met or missed for one detector: {(variant, metric): (real, mean, ci, ok)}."""
    out = {}
    for variant in VARIANTS:
        for metric in ("HOTA", "MOTA"):
            real = entry["real"].scores[variant][metric]
            m, ci = mean_ci([a.scores[variant][metric] for a in entry["sim"]])
            out[(variant, metric)] = (real, m, ci, abs(m - real) <= TARGETS[metric])
    for b, _bin in enumerate(RECALL_BINS):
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
    return spearmanr(x, y).correlation


def run(detectors=DETECTORS, seeds: int = 5, profiles=None, work="out/sim_to_real",
        in_sample: bool = True, workers: int | None = None, progress=None, labels=None,
        calib=None, sequences=None, effects: bool = True) -> dict:
    """validate() into `work`, and its results as work/results.json; the results."""
    res = validate(detectors, seeds, profiles, work, sequences=sequences, in_sample=in_sample,
                   workers=workers, progress=progress, labels=labels, calib=calib,
                   effects=effects)
    write_atomic(Path(work) / "results.json", results_json(res) + "\n")
    return res


# ----------------------------------------------------------------------------------------
# the effect certificate: what users take from the testbed are effects (HOTA(on) − HOTA(off)),
# so each is measured on the real files and, paired by seed, on the replays

def effect_rows(entry: dict, in_sample: bool = False) -> list[dict]:
    """One detector's effects (EFFECTS) on val (or on the profile's fit sequences): the real
    one, the replays' per-seed on − off with mean and 95 % interval, and the verdict: met when
    |real − mean| <= EFFECT_TARGET and, wherever |real| >= EFFECT_SIGN, the same sign."""
    real = entry.get("real_fit") if in_sample else entry.get("real")
    sims = _fit_arms(entry) if in_sample else [a for a in entry["sim"] if a is not None]
    rows = []
    for key, label, on, off in EFFECTS:
        if real is None or not {on, off} <= set(real.scores):
            continue
        r = real.scores[on]["HOTA"] - real.scores[off]["HOTA"]
        per_seed = [a.scores[on]["HOTA"] - a.scores[off]["HOTA"] for a in sims
                    if {on, off} <= set(a.scores)]
        if not per_seed:
            continue
        m, ci = mean_ci(per_seed)
        close = bool(abs(m - r) <= EFFECT_TARGET)
        signed = bool(abs(r) < EFFECT_SIGN or np.sign(m) == np.sign(r))
        why = [] if close else [f"replays {m - r:+.2f} off"]
        why += [] if signed else ["the sign differs"]
        rows.append({"effect": key, "label": label, "on": on, "off": off, "real": r,
                     "mean": m, "ci": ci, "per_seed": per_seed, "gap": m - r,
                     "met": close and signed, "why": why,
                     "real_inside_interval": bool(abs(m - r) <= ci),
                     "real_inside_seeds": bool(min(per_seed) <= r <= max(per_seed))})
    return rows


def certificate_numbers(results: dict, command: str | None = None) -> dict:
    """Every number of the report, as the report computes it (written by --json)."""
    dets = {}
    for det, e in results["detectors"].items():
        v = verdicts(e)
        level = []
        for var in VARIANTS:
            row = {"variant": var, "real": {m: _val(e["real"], var, m) for m in METRICS},
                   "sim_mean": {m: _sim(e, var, m)[0] for m in METRICS},
                   "sim_ci": {m: _sim(e, var, m)[1] for m in METRICS},
                   "sim_per_seed": {m: [_val(a, var, m) for a in e["sim"]] for m in METRICS},
                   "met": {m: bool(v[(var, m)][3]) for m in ("HOTA", "MOTA")}}
            if e.get("real_fit") is not None and _fit_arms(e):
                row["in_sample"] = {m: {"real": _val(e["real_fit"], var, m), "sim": mean_ci(
                    [_val(a, var, m) for a in _fit_arms(e)])} for m in ("HOTA", "MOTA")}
            level.append(row)
        recall = [{"bin": _bin_label(lo, hi), "real": v[("recall", b)][0],
                   "sim_mean": v[("recall", b)][1], "sim_ci": v[("recall", b)][2],
                   "met": bool(v[("recall", b)][3])} for b, (lo, hi) in enumerate(RECALL_BINS)]
        dets[det] = {"name": DETECTOR_NAMES.get(det, det), "sequences": e["sequences"],
                     "fit_sequences": e["fit_sequences"], "profile": e["profile"],
                     "detections": e.get("detections"), "preset": e.get("preset", det),
                     "level": level, "recall": recall, "effects": effect_rows(e),
                     "effects_in_sample": effect_rows(e, in_sample=True),
                     "real_stats": e["real"].stats,
                     "sim_stats": [a.stats for a in e["sim"]]}
    return {"command": command, "split": results["split"], "seeds": results["seeds"],
            "seconds": results.get("seconds"), "units": dict(UNITS),
            "targets": {**TARGETS, "effect": EFFECT_TARGET, "effect_sign": EFFECT_SIGN},
            "detectors": dets}


def effects_summary(results: dict, command: str) -> dict:
    """The effect certificate alone, compactly (reports/sim_to_real/effects.json, which the
    flagship reports read to set the replays' and the real data's word beside theirs; effects
    in HOTA points, `units` percent)."""
    out = {"command": command, "split": results["split"], "seeds": results["seeds"],
           "target": EFFECT_TARGET, "sign": EFFECT_SIGN, "units": dict(UNITS), "detectors": {}}
    for det, e in results["detectors"].items():
        out["detectors"][det] = {r["effect"]: {k: r[k] for k in ("real", "mean", "ci", "met")}
                                 | {"n": len(r["per_seed"])} for r in effect_rows(e)}
    return out


# ----------------------------------------------------------------------------------------
# report: every number comes from the results (deterministic for given seeds), every verdict
# from TARGETS

PCT = {"HOTA", "MOTA", "DetA", "AssA", "LocA"}     # the rates of METRICS: percent, 2 decimals


def _fmt(x, nd=2) -> str:
    return "–" if x is None or (isinstance(x, float) and np.isnan(x)) else f"{x:.{nd}f}"


def _val(arm, variant, metric) -> float:
    return arm.scores[variant][metric]


def _sim(entry, variant, metric) -> tuple[float, float]:
    return mean_ci([_val(a, variant, metric) for a in entry["sim"]])


def _in_sample_table(results) -> list[str]:
    """The certificate's targets on the profiles' own fit sequences (what the model misses,
    without val's difference from them)."""
    items = [(d, e) for d, e in results["detectors"].items()
             if e.get("real_fit") is not None and _fit_arms(e)]
    if not items:
        return []
    n = min(len(_fit_arms(e)) for _, e in items)
    out = [
        "",
        f"The same on each profile's own fit sequences (in-sample, {_seeds(n)}; sim − real, "
        "± the 95 % interval):",
        "",
        "| detector | variant | HOTA real | ΔHOTA | MOTA real | ΔMOTA | targets |",
        "|---|---|---|---|---|---|---|",
    ]
    for det, e in items:
        for var in VARIANTS:
            cells, ok = [], True
            for m in ("HOTA", "MOTA"):
                r = e["real_fit"].scores[var][m]
                d, c = mean_ci([a.scores[var][m] - r for a in _fit_arms(e)])
                ok &= abs(d) <= TARGETS[m]
                cells += [f"{r:.2f}", f"{d:+.2f} ± {c:.2f}"]
            out.append(f"| {DETECTOR_NAMES.get(det, det)} | `{var}` | " + " | ".join(cells) +
                       f" | {'met' if ok else 'missed'} |")
    return out


def _seed_range(entry, variant, metric) -> tuple[float, float]:
    """(lowest, highest) value of a metric over the replays' seeds."""
    per_seed = [_val(a, variant, metric) for a in entry["sim"]]
    return min(per_seed), max(per_seed)


def _fit_arms(entry) -> list:
    """The in-sample replays (a list; one Arm in results written before they had seeds)."""
    f = entry.get("sim_fit")
    if f is None:
        return []
    return [a for a in (f if isinstance(f, list) else [f]) if a is not None]


def _seeds(n: int) -> str:
    return f"{n} seed{'s' if n != 1 else ''}"


def _bin_label(lo, hi) -> str:
    return f"{lo:g}+ m" if hi == float("inf") else f"{lo:g}–{hi:g} m"


def _run_label(a, b) -> str:
    return f"{a}" if a == b else (f"{a}+" if b > 10 ** 6 else f"{a}–{b}")


def _frames(a, b) -> str:
    return "1 frame" if (a, b) == (1, 1) else f"{_run_label(a, b)} frames"


def write_report(results: dict, out_dir, command: str, visibility: dict | None = None) -> Path:
    """out_dir/README.md and its figures from the results of run(), with the sensor's
    visibility against KITTI's labels when given (visibility_table), as a published report
    (replaced whole; a folder that is not one is refused, sim.io.outdir)."""
    out_dir = Path(out_dir)
    with staged(out_dir, REPORT, "--out") as tmp:
        _write(results, visibility, tmp, command)
    return out_dir / "README.md"


def _write(results: dict, visibility: dict | None, out_dir: Path, command: str) -> None:
    dets = list(results["detectors"])
    lines = ["# Sim-to-real: the simulated detector against the real one on KITTI val", "",
             f"Regenerate: `{command}` (replays, tracking and scoring of every seed; four "
             "detectors × 5 seeds with the effect certificate and without the in-sample "
             "replays, `--no-in-sample`: 969 CPU-seconds measured, about 8 minutes on 2 free "
             "cores; the in-sample replays add about 10 CPU-minutes). Every number below is "
             "deterministic for these seeds.", ""]
    lines += _conditions(results)
    lines += ["", "![HOTA, real vs replayed](fig_hota.png)", ""]
    lines += _certificate(results)
    lines += _recall_table(results)
    lines += ["", "![recall by range, real vs replayed](fig_recall.png)", ""]
    lines += _missed(results)
    lines += _effects_section(results)
    for det in dets:
        lines += _detector_section(det, results["detectors"][det])
    if visibility is not None:
        lines += _visibility_section(visibility)
    (out_dir / "README.md").write_text("\n".join(lines) + "\n")
    _fig_hota(results, out_dir / "fig_hota.png")
    _fig_recall(results, out_dir / "fig_recall.png")
    if any(effect_rows(e) for e in results["detectors"].values()):
        (out_dir / "effects.json").write_text(json.dumps(
            effects_summary(results, command), indent=1, sort_keys=True) + "\n")


# ----------------------------------------------------------------------------------------

def _conditions(results) -> list[str]:
    any_det = next(iter(results["detectors"].values()))
    return [
        "## Conditions", "",
        f"- **Fit on train-minus-val, compare on {results['split']}**: each detector's profile "
        "(`data/profiles/<detector>.yaml`, `robmot fit-profile`) was fitted on "
        f"{len(any_det['fit_sequences'])} sequences ({', '.join(any_det['fit_sequences'])}); "
        "the validation refuses a profile fitted on any sequence it scores. Val = "
        f"{', '.join(any_det['sequences'])} (CasA's files lack 0019: CasA is compared on the "
        "other ten).",
        "- **Replay**: the `kitti_replay` scenario — the truth is each val sequence's labels "
        "(LiDAR frame, no ego poses), the sensor sees the labelling camera's field of view "
        "with height-aware occlusion and detects boxes the geometry calls hidden at the "
        "fitted rate (every labelled box was visible to the labeller) — once per seed "
        f"(seeds 0–{results['seeds'] - 1}); its detections are KITTI files with projected 2D "
        "boxes." + _head_start_condition(results),
        "- **Scored exactly as the real files**: the same `robmot track` (the detector's "
        "appendix preset; `robmot` = the paper online, `robmot-code` = the authors' code "
        "choices and their writing) and `robmot eval` (TrackEval Kitti2DBox, Car), and the "
        "detector statistics with `robmot fit-profile`'s own matching (Hungarian, BEV centre "
        "≤ 2 m, Car/Van/Truck/Tram labels; a false box is matched to none and lies outside "
        "DontCare regions).",
        "- Simulated values: mean over seeds ± the 95 % interval (Student t). Targets: "
        f"|ΔHOTA| ≤ {TARGETS['HOTA']:g} and |ΔMOTA| ≤ {TARGETS['MOTA']:g} points per detector "
        f"and variant, recall per range bin within {TARGETS['recall']:g}.",
        "- **In-sample check**: replays of the profile's own fit sequences (the same seeds) "
        "against the real detector on them, to tell what the model misses from what val does "
        "differently."]


def _certificate(results) -> list[str]:
    out = ["", "## The certificate: tracker scores, real vs replayed", "",
           "| detector | variant | HOTA real | HOTA sim | ΔHOTA | MOTA real | MOTA sim | ΔMOTA "
           "| IDSW real / sim | MT real / sim | target |",
           "|---|---|---|---|---|---|---|---|---|---|---|"]
    for det, e in results["detectors"].items():
        v = verdicts(e)
        for var in VARIANTS:
            hr, hm, hc, hok = v[(var, "HOTA")]
            mr, mm, mc, mok = v[(var, "MOTA")]
            idr, (idm, _) = _val(e["real"], var, "IDSW"), _sim(e, var, "IDSW")
            mtr, (mtm, _) = _val(e["real"], var, "MT"), _sim(e, var, "MT")
            tgt = "met" if hok and mok else "missed (" + ", ".join(
                n for n, ok in (("HOTA", hok), ("MOTA", mok)) if not ok) + ")"
            out.append(
                f"| {DETECTOR_NAMES.get(det, det)} | `{var}` | {hr:.2f} | {hm:.2f} ± {hc:.2f} | "
                f"**{hm - hr:+.2f}** | {mr:.2f} | {mm:.2f} ± {mc:.2f} | **{mm - mr:+.2f}** "
                f"| {idr:.0f} / {idm:.1f} | {mtr:.0f} / {mtm:.1f} | {tgt} |"
            )
    out += _in_sample_table(results)
    out += ["", "Every score, real vs replayed (mean over seeds):", "",
            "| detector | variant | " + " | ".join(METRICS) + " | confirmation latency [frames] |",
            "|---|---|" + "---|" * (len(METRICS) + 1)]
    for det, e in results["detectors"].items():
        for var in VARIANTS:
            real = [_fmt(_val(e["real"], var, m), 2 if m in PCT else 0) for m in METRICS]
            sim = [_fmt(_sim(e, var, m)[0], 2 if m in PCT else 1) for m in METRICS]
            lat_r = e["real"].scores[var]["confirm_latency_frames"]
            lat_s = mean_ci([a.scores[var]["confirm_latency_frames"] for a in e["sim"]])[0]
            out.append(f"| {DETECTOR_NAMES.get(det, det)} | `{var}` | " + " | ".join(
                f"{r} / {s}" for r, s in zip(real, sim, strict=False)) + f" | {_fmt(lat_r, 1)} / "
                f"{_fmt(lat_s, 1)} |")
    return out


def _recall_table(results) -> list[str]:
    out = ["", "## Recall per range bin (Car labels, any score)", "",
           "| detector | " + " | ".join(_bin_label(lo, hi) + " real / sim" for lo, hi in
                                      RECALL_BINS) + " | within 0.05 |",
           "|---|" + "---|" * (len(RECALL_BINS) + 1)]
    for det, e in results["detectors"].items():
        v = verdicts(e)
        cells, ok = [], True
        for b in range(len(RECALL_BINS)):
            r, m, c, good = v[("recall", b)]
            ok &= bool(good)
            cells.append(f"{_fmt(r, 3)} / {_fmt(m, 3)} ± {_fmt(c, 3)}")
        out.append(f"| {DETECTOR_NAMES.get(det, det)} | " + " | ".join(cells) +
                   f" | {'yes' if ok else 'no'} |")
    return out


def _missed(results) -> list[str]:
    out = ["", "## Targets missed, and which statistic the model misses", ""]
    any_missed = False
    for det, e in results["detectors"].items():
        v = verdicts(e)
        for var in VARIANTS:
            bad = [m for m in ("HOTA", "MOTA") if not v[(var, m)][3]]
            if not bad:
                continue
            any_missed = True
            d = {m: _sim(e, var, m)[0] - _val(e["real"], var, m) for m in METRICS}
            parts = [f"{m} {d[m]:+.{2 if m in PCT else 0}f}" for m in
                     ("DetA", "AssA", "LocA", "FN", "FP")]
            fit = ""
            if e.get("real_fit") is not None and _fit_arms(e):
                fa = _fit_arms(e)
                fh, fhc = mean_ci(
                    [a.scores[var]["HOTA"] - e["real_fit"].scores[var]["HOTA"] for a in fa]
                )
                fm, fmc = mean_ci(
                    [a.scores[var]["MOTA"] - e["real_fit"].scores[var]["MOTA"] for a in fa]
                )
                fit = (f"; on its own fit sequences ({_seeds(len(fa))}): ΔHOTA {fh:+.2f} ± "
                       f"{fhc:.2f}, ΔMOTA {fm:+.2f} ± {fmc:.2f}")
            m0 = bad[0]                           # the first missed metric
            hr = _val(e["real"], var, m0)
            lo, hi = _seed_range(e, var, m0)
            hm, hc = _sim(e, var, m0)
            fit += (f"; the real {m0} lies {'inside' if abs(hm - hr) <= hc else 'outside'} the "
                    f"replays' 95 % interval and {'inside' if lo <= hr <= hi else 'outside'} "
                    f"their per-seed range {lo:.2f}–{hi:.2f}")
            out.append(f"- **{DETECTOR_NAMES.get(det, det)} `{var}`** misses {' and '.join(bad)} "
                       f"(sim − real: " + ", ".join(parts) + fit + ").")
    if not any_missed:
        out.append("Every target is met.")
        return out
    out += ["", "What the numbers say the model misses (see the per-detector sections):", "",
            *_why(results)]
    return out


def _effect_cell(r: dict) -> str:
    return f"{r['real']:+.2f} \\| {r['mean']:+.2f} ± {r['ci']:.2f} {'✓' if r['met'] else '✗'}"


def effects_table(results: dict) -> list[str]:
    """The effect certificate as one table: detector rows, effect columns, each cell
    real \\| replays' mean ± 95 % interval and ✓ (met) or ✗ (missed)."""
    rows = {det: {r["effect"]: r for r in effect_rows(e)}
            for det, e in results["detectors"].items()}
    keys = [k for k, *_ in EFFECTS if any(k in r for r in rows.values())]
    if not keys:
        return []
    label = {k: lab for k, lab, *_ in EFFECTS}
    out = ["| detector | " + " | ".join(label[k] for k in keys) + " |",
           "|---|" + "---|" * len(keys)]
    for det, r in rows.items():
        out.append(f"| {DETECTOR_NAMES.get(det, det)} | " + " | ".join(
            _effect_cell(r[k]) if k in r else "–" for k in keys) + " |")
    return out


def _effects_section(results) -> list[str]:
    table = effects_table(results)
    if not table:
        return []
    rows = [(det, r) for det, e in results["detectors"].items() for r in effect_rows(e)]
    met = sum(r["met"] for _, r in rows)
    n = min(len(r["per_seed"]) for _, r in rows)
    out = ["", "## The effect certificate: what the replays say an effect is worth", "",
           "What users take from the testbed are effects — \"D_t is worth X\", \"validity "
           "removes Y\", \"tracker A beats B by Z\" — so each is measured on the real files "
           "and on the replays: effect = HOTA(on) − HOTA(off) on KITTI "
           f"{results['split']}, real detections against the real labels, and per seed on "
           "the same replay (both trackers see the same boxes), mean ± 95 % interval over "
           f"{_seeds(n)}. D_t and validity are switched off in the detector's own preset "
           "(`use_dt_noise`, `use_validity`), for `robmot` (online) and `robmot-code` (the "
           "authors' code choices and their writing); the code choices are `robmot-code` − "
           "`robmot`; the peers `castrack` and `ab3dmot` run with their own configuration for "
           "the detector (`robmot track --tracker T --preset DET`). **Met** when |real − "
           f"replays' mean| ≤ {EFFECT_TARGET:g} HOTA point and, wherever |real| ≥ "
           f"{EFFECT_SIGN:g}, the same sign. Nothing is tuned to agree.", "",
           "Each cell: real \\| replays' mean ± 95 % interval, ✓ met, ✗ missed.", "",
           *table, "",
           f"**{met} of {len(rows)} effects met.**"]
    missed = [(det, r) for det, r in rows if not r["met"]]
    if missed:
        out += ["", "The misses, plainly:", ""]
        for det, r in missed:
            lo, hi = min(r["per_seed"]), max(r["per_seed"])
            out.append(f"- **{DETECTOR_NAMES.get(det, det)}, {r['label']}**: real "
                       f"{r['real']:+.2f}, replays {r['mean']:+.2f} ± {r['ci']:.2f} (per seed "
                       f"{lo:+.2f} to {hi:+.2f}): {' and '.join(r['why'])}; the real effect "
                       f"lies {'inside' if r['real_inside_seeds'] else 'outside'} the seeds' "
                       "range.")
    fit = [(det, r) for det, e in results["detectors"].items()
           for r in effect_rows(e, in_sample=True)]
    if fit:
        out += ["", "On each profile's own fit sequences (in-sample, the arms tracked with "
                "`robmot` and `robmot-code` only), the code choices' effect, real \\| "
                "replays: " + "; ".join(
                    f"{DETECTOR_NAMES.get(det, det)} {_effect_cell(r)}" for det, r in fit
                    if r["effect"] == "code_choices") + "."]
    return out


def _head_start_condition(results) -> str:
    with_hs = [
        DETECTOR_NAMES.get(d, d) for d, e in results["detectors"].items() if e.get("head_start")
    ]
    if not with_hs:
        return ""
    return (" Where the profile has a `head_start` section (" + ", ".join(with_hs) + "), each "
            "Car label track begins a drawn head start earlier (the share and length fitted on "
            "the fit sequences, by range of the label's first box; the label's first box moved "
            "back at its velocity): frames the sensor sees, not labels, so they are scored as "
            "the real detector's unlabelled early boxes are (docs/sim_to_real.md).")


def _why(results) -> list[str]:
    det_items = list(results["detectors"].items())
    loca = [np.mean([_sim(e, v, "LocA")[0] - _val(e["real"], v, "LocA") for v in VARIANTS])
            for _, e in det_items]
    near_real = [e["real"].stats["recall_by_range"][0] for _, e in det_items]
    near_fit = [e["real_fit"].stats["recall_by_range"][0] if e.get("real_fit") else None
                for _, e in det_items]
    near_sim = [mean_ci([a.stats["recall_by_range"][0] for a in e["sim"]])[0]
                for _, e in det_items]
    fp = [(_sim(e, "robmot-code", "FP")[0], _val(e["real"], "robmot-code", "FP"))
          for _, e in det_items]
    names = [DETECTOR_NAMES.get(d, d) for d, _ in det_items]
    parts = [{m: _sim(e, "robmot", m)[0] - _val(e["real"], "robmot", m)
              for m in ("DetA", "AssA", "LocA")} for _, e in det_items]
    largest = {}
    for n, d in zip(names, parts, strict=False):
        largest.setdefault(max(d, key=lambda m: abs(d[m])), []).append(n)
    loc_smallest = all(abs(d["LocA"]) <= min(abs(d["DetA"]), abs(d["AssA"])) for d in parts)
    out = [
        f"- **Localisation** (LocA {min(loca):+.2f} to {max(loca):+.2f} points, sim − real). "
        "The profile draws each error channel (x, y, z, l, w, h, yaw) from heavy-tailed tables "
        "chosen by how low the box's score is for its range and visibility and how visible it "
        "is, coupled by a Gaussian copula, with a per-object scale the channels share (a car "
        "placed badly stays placed badly) and a factor per range bin fitted so the drawn boxes "
        "meet the labels' 2D boxes with the real boxes' mean IoU; a real detector's error also "
        "depends on which faces of the car its LiDAR sees, which no per-class table holds. "
        "LocA itself is "
        + ("the smallest" if loc_smallest else "only one") +
        " part of the HOTA gap of `robmot` (sim − real DetA / AssA / LocA: " +
        ", ".join(f"{n} {d['DetA']:+.2f} / {d['AssA']:+.2f} / {d['LocA']:+.2f}"
                  for n, d in zip(names, parts, strict=False)) +
        "); the largest is " +
        "; ".join(f"{m} for {', '.join(ns)}" for m, ns in largest.items()) +
        ". The box quality reaches AssA through HOTA's strict IoU thresholds; the rest of the "
        "AssA gap is how the replay's tracks begin (the real detector is already tracking half "
        "the cars when their labels start; " + (
            "the replay's car exists a fitted head start before its label, the profile's "
            "`head_start`, but its early boxes are drawn by the sensor model, with its misses "
            "and scores" if any(e.get("head_start") for _, e in det_items) else
            "a replay's truth starts with the label") + ") and, less, "
        "how often they are interrupted: [docs/sim_to_real_gap.md](../../docs/sim_to_real_gap.md) "
        "measures them.",
        "- **Val is not train-minus-val**: the real detectors' recall at 0–40 m is "
        + ", ".join(f"{n} {_fmt(v, 3)} on val vs {_fmt(f, 3)} on the fit sequences"
                    for n, v, f in zip(names, near_real, near_fit, strict=False)) +
        "; the replays, fitted on the latter, give " +
        ", ".join(f"{n} {_fmt(s, 3)}" for n, s in zip(names, near_sim, strict=False)) +
        " on val. A miss rate two or three times the real one near the ego means as many more "
        "gaps in a tracked car's life, which the online tracker does not report and may have "
        "to confirm again (FN and AssA follow); a lower one the reverse. The in-sample "
        "comparison (the per-detector tables' last two columns, and ΔHOTA / ΔMOTA on the fit "
        "sequences above) separates this from what the model itself misses.",
        "- **False tracks**: `robmot-code` FP real vs sim " +
        ", ".join(f"{n} {r:.0f} / {s:.0f}" for n, (s, r) in zip(names, fp, strict=False)) +
        ". Most real ones are long, high-scoring runs of false boxes on unlabelled objects "
        "outside DontCare regions; the profile's ghost classes (run length × mean score) "
        "bring them back in number, but where such objects stand and how a tracker keeps them "
        "depends on the scene, not on a histogram." + (
            " With a head start, a replayed car's boxes before its label are false boxes for "
            "the evaluation and the detector statistics, as the real detector's are; the "
            "profile's ghost classes were fitted without the real runs that lead into a label "
            "track's first box (the head start draws those), so they are not drawn twice."
            if any(e.get("head_start") for _, e in det_items) else "")]
    spread = []
    for det, e in det_items:
        v = verdicts(e)
        for var in VARIANTS:
            if v[(var, "HOTA")][3]:
                continue
            hr = _val(e["real"], var, "HOTA")
            lo, hi = _seed_range(e, var, "HOTA")
            if lo <= hr <= hi:
                spread.append(f"{DETECTOR_NAMES.get(det, det)} `{var}` (real {hr:.2f}, replays "
                              f"{lo:.2f}–{hi:.2f})")
    if spread:
        out.append(
            "- **The tracker's own spread**: for " + ", ".join(spread) + " the real HOTA lies "
            "inside the range of the replays' seeds. A preset that confirms many cars near its "
            "threshold turns small differences of the draw into large ones of the score, so one "
            "real run is one draw of about that spread; its miss says the replays' mean differs, "
            "not that the real run is unlike a replay. Which tracks tip over, and why, is in "
            "[docs/sim_to_real.md](../../docs/sim_to_real.md) (\"After the head start\").")
    return out


def _detector_section(det, e) -> list[str]:
    real, sims = e["real"].stats, [a.stats for a in e["sim"]]
    fit = e.get("real_fit").stats if e.get("real_fit") else None
    fit_sims = [a.stats for a in _fit_arms(e)]
    if not fit_sims:
        fit = None

    def sim(key, i=None, arms=None):
        vals = [s[key] if i is None else s[key][i] for s in (sims if arms is None else arms)]
        return mean_ci(vals)

    def row(label, key, i=None, nd=3):
        r = real[key] if i is None else real[key][i]
        m, c = sim(key, i)
        cells = [label, _fmt(r, nd), f"{_fmt(m, nd)} ± {_fmt(c, nd)}"]
        if fit is not None:
            fr = fit[key] if i is None else fit[key][i]
            fm, fc = sim(key, i, fit_sims)
            cells += [_fmt(fr, nd), f"{_fmt(fm, nd)} ± {_fmt(fc, nd)}"]
        return "| " + " | ".join(cells) + " |"

    head = "| statistic | real (val) | replayed (val) |" + \
        (f" real (fit sequences) | replayed (fit sequences, {_seeds(len(fit_sims))}) |"
         if fit else "")
    out = ["", f"## {DETECTOR_NAMES.get(det, det)}", "",
           f"Profile `{e['profile']}`: {e['profile_source'].get('summary', '')}.", "",
           head, "|---|---|---|" + ("---|---|" if fit else "")]
    for b, (lo, hi) in enumerate(RECALL_BINS):
        out.append(row(f"recall {_bin_label(lo, hi)}", "recall_by_range", b))
    for k in range(4):
        out.append(row(f"recall at KITTI occluded {k}", "recall_by_occlusion", k))
    for i, q in enumerate(("q10", "q50", "q90")):
        out.append(row(f"true-positive score {q}", "true_score_q", i, 2))
    for i, q in enumerate(("q10", "q50", "q90")):
        out.append(row(f"false-box score {q}", "false_score_q", i, 2))
    out.append(row("false boxes a frame", "false_per_frame", None, 2))
    out.append(row("false boxes a frame, score > 0", "false_per_frame_pos", None, 3))
    out.append(row("boxes in DontCare regions a frame (not simulated)", "dontcare_per_frame",
                   None, 2))
    out.append(row("false-box runs a frame", "runs_per_frame", None, 2))
    for i, (a, b) in enumerate(RUN_LENGTH_BINS):
        out.append(row(f"share of runs {_frames(a, b)} long", "run_lengths", i, 3))
    out.append(row("D_t σx² [m²]", "dt_var", 0, 4))
    out.append(row("D_t σy² [m²]", "dt_var", 1, 4))
    return out


def _visibility_section(vis) -> list[str]:
    edges = vis["edges"]
    labels = ["0 (hidden)", f"(0, {edges[2]:g})"] + \
        [f"{edges[i]:g}–{edges[i + 1]:g}" for i in range(2, len(edges) - 1)] + [f"{edges[-1]:g}–1"]
    out = ["", "## Visibility against KITTI's labels", "",
           f"Every label vehicle (Car, Van, Truck, Tram) of the 21 training sequences "
           f"({vis['boxes']} boxes), its visible fraction by the sensor's geometry (the "
           "labelling camera's view, other labelled objects — pedestrians and cyclists included "
           "— as occluders) against KITTI's `occluded` (0 fully visible, 1 partly, 2 largely, "
           "3 unknown). Rows: visible fraction; columns: `occluded` 0 / 1 / 2 / 3.", "",
           "| visible fraction | BEV (heights ignored) | with heights (`occlusion: height`) |",
           "|---|---|---|"]
    for i, lab in enumerate(labels):
        out.append(f"| {lab} | {' / '.join(map(str, vis['bev'][i]))} | "
                   f"{' / '.join(map(str, vis['height'][i]))} |")
    hid_b, hid_h = vis["bev"][0], vis["height"][0]
    out += ["",
            f"Where they disagree. BEV called {sum(hid_b)} boxes hidden, {hid_b[0] + hid_b[1]} of "
            f"which KITTI's labeller saw fully or partly (`occluded` 0 or 1): every car behind a "
            "car was hidden, although a LiDAR (and the camera) 1.7 m up sees its roof and upper "
            f"body. With heights (`occlusion: height`, the fix) {sum(hid_h)} are hidden, "
            f"{hid_h[0] + hid_h[1]} of them `occluded` 0 or 1, and the rest spread over the low "
            "visible fractions, mostly as KITTI's `occluded` 2 (largely occluded). Boxes KITTI "
            f"calls fully visible that the geometry calls hidden: BEV "
            f"{to_percent(vis['bev_visible_called_hidden']):.2f} %, with heights "
            f"{to_percent(vis['height_visible_called_hidden']):.2f} %. The rank correlation with "
            f"−`occluded` does not rise (BEV {vis['bev_spearman']:.3f}, with heights "
            f"{vis['height_spearman']:.3f}): KITTI's levels are coarse and the labeller's, and "
            "what neither geometry can know are occluders nobody labelled (trees, poles, walls, "
            "unlabelled parked cars) — most of the boxes both call fully visible that KITTI "
            "calls partly occluded. The detection tables are fitted on this geometry's visible "
            "fraction, not on KITTI's levels, so a replay and a scripted scene use the same "
            "scale.", "",
            "In-FOV fraction (the share of a box's bearings inside the camera's view) against "
            "KITTI's `truncated` 0 / 1 / 2:", "", "| in-FOV fraction | truncated 0 / 1 / 2 |",
            "|---|---|"]
    for i, lab in enumerate(labels):
        out.append(f"| {lab} | {' / '.join(map(str, vis['fov'][i]))} |")
    out += ["", "KITTI truncation is the image's: near cars cut by the image's bottom edge are "
            "truncated with every bearing in view (the geometry has no vertical field of view), "
            "and a box's 2D projection is cut where its bearings are not. Truncated label boxes "
            "are distractors in KITTI's evaluation, so they matter only through the tracker."]
    return out


# ----------------------------------------------------------------------------------------

def _pyplot():
    import matplotlib  # here, not at the top: matplotlib is slow to import (start-up)

    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt  # optional: matplotlib (the testbed extra)

    return plt


def _fig_hota(results, path: Path) -> None:
    plt = _pyplot()
    dets = list(results["detectors"])
    fig, axes = plt.subplots(1, 2, figsize=(10, 3.8), dpi=100)
    x = np.arange(len(dets))
    for ax, metric in zip(axes, ("HOTA", "MOTA"), strict=False):
        for k, var in enumerate(VARIANTS):
            real = [_val(results["detectors"][d]["real"], var, metric) for d in dets]
            sim = [_sim(results["detectors"][d], var, metric) for d in dets]
            off = (k - 0.5) * 0.4
            ax.bar(x + off - 0.1, real, 0.2, color=("#1f77b4", "#d62728")[k],
                   label=f"{var}, real")
            ax.bar(x + off + 0.1, [m for m, _ in sim], 0.2, yerr=[c for _, c in sim],
                   color=("#aec7e8", "#ff9896")[k], label=f"{var}, replayed", capsize=2)
        ax.set_xticks(x, [DETECTOR_NAMES.get(d, d) for d in dets])
        ax.set_ylabel(f"{metric} on KITTI val [%]")
        ax.set_ylim(40, 95)
        ax.grid(axis="y", alpha=0.3)
    axes[0].legend(fontsize=7, ncol=2, loc="upper left")
    fig.suptitle("Real detections vs their replays (profiles fitted on train-minus-val)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)


def _fig_recall(results, path: Path) -> None:
    plt = _pyplot()
    dets = list(results["detectors"])
    fig, ax = plt.subplots(figsize=(7, 3.6), dpi=100)
    x = np.arange(len(RECALL_BINS))
    w = 0.8 / len(dets)
    for i, d in enumerate(dets):
        e = results["detectors"][d]
        real = [e["real"].stats["recall_by_range"][b] for b in range(len(RECALL_BINS))]
        sim = [mean_ci([a.stats["recall_by_range"][b] for a in e["sim"]])
               for b in range(len(RECALL_BINS))]
        pos = x + (i - len(dets) / 2 + 0.5) * w
        ax.bar(pos, real, w * 0.45, color=f"C{i}", label=f"{DETECTOR_NAMES.get(d, d)} real")
        ax.bar(pos + w * 0.45, [m for m, _ in sim], w * 0.45, yerr=[c for _, c in sim],
               color=f"C{i}", alpha=0.45, label=f"{DETECTOR_NAMES.get(d, d)} replayed", capsize=2)
    ax.set_xticks(x + w * 0.2, [_bin_label(lo, hi) for lo, hi in RECALL_BINS])
    ax.set_ylabel("recall (Car labels)")
    ax.set_ylim(0, 1.05)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=6, ncol=4, loc="lower left")
    fig.tight_layout()
    fig.savefig(path, metadata={"Software": None})
    plt.close(fig)


def results_json(results: dict) -> str:
    """The results as JSON (for out/sim_to_real/results.json): the arms' scores as in memory
    (rates in percent, the `units` field says so), the detector statistics (`stats`: recall,
    shares) as fractions, as `robmot fit-profile` measures them."""
    def plain(x):
        if hasattr(x, "scores"):
            return {"scores": x.scores, "stats": x.stats}
        if isinstance(x, dict):
            return {k: plain(v) for k, v in x.items()}
        if isinstance(x, (list, tuple)):
            return [plain(v) for v in x]
        return x

    return json.dumps(plain(results) | {"order": list(results["detectors"]),
                                        "units": dict(UNITS)},
                      indent=1, sort_keys=True, default=float)


def read_results(path) -> dict:
    """The results of run() back from its results.json (Arms again, the detectors in their
    order): write_report on them writes the report the run wrote. A results.json written
    before rates were percent (no `units` field: scores as fractions) is converted."""
    p = Path(path)
    try:
        data = json.loads(p.read_text(encoding="utf-8"))
        order = data.pop("order", None) or list(data["detectors"])
        now = current(data, str(p))
        data.pop("units", None)

        def arm(d):
            if d is None:
                return None
            return Arm(d["scores"] if now else in_percent(d["scores"]), d["stats"])

        for e in data["detectors"].values():
            for k in ("real", "real_fit"):
                if e.get(k) is not None:
                    e[k] = arm(e[k])
            e["sim"] = [arm(a) for a in e["sim"]]
            if e.get("sim_fit") is not None:
                e["sim_fit"] = [arm(a) for a in e["sim_fit"]]
        data["detectors"] = {d: data["detectors"][d] for d in order}
    except (OSError, ValueError, KeyError, TypeError) as exc:
        raise UserError(f"{p}: not the results.json of a `robmot sim-to-real` run "
                        f"({type(exc).__name__}: {exc})") from None
    return data
