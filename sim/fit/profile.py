"""Fit a detector profile (sim/sensor/fitted.py) from KITTI labels and a real detector's files.

    profile = fit_profile(labels_dir, det_dir, calib_dir, split="train-minus-val", name="casa")

What is matched (per frame, as `robmot calibrate` matches): label boxes of the vehicle classes
(Car, Van, Truck, Tram) and detections, Hungarian on BEV centre distance in the LiDAR frame,
pairs within `gate` metres. Then every detection is one of

    true        matched to a Car label          → detection, scores, localisation
    other       matched to a Van, Truck or Tram → the detection factor of that kind
    duplicate   unmatched, within `gate` of a label box that has its own match
    dontcare    unmatched, its 2D box more than half inside a DontCare region (TrackEval's
                crowd-ignore rule: such boxes are neither true nor false for KITTI's
                evaluation; counted, not simulated)
    false       the rest: linked frame to frame into runs (Hungarian on BEV distance from the
                run's last box, within `link_gate` metres, up to `max_gap` frames missing);
                one-box runs are clutter, longer runs ghosts; when the profile has a
                head_start section, runs that lead into a Car label track's first box
                (`head_start_runs`) are left out: the head start draws them

and every label box of those classes is detected (it has a match) or not. The label boxes'
range, visible fraction and crop position come from the testbed's own geometry — the truth as
a `kitti` source gives it, seen by a sensor with `view: source` and `occlusion: height` — so the
fitted numbers mean in simulation what they meant on the real data.

Fits, each by maximum likelihood unless stated (one file of sim/fit each; the matching is
sim.fit.observations):
- P(detected | range bin, visible bin) per cell with the crop factor σ((X − |x|)/s) fitted
  jointly (alternating), a Beta(2) pull towards the range bin's pooled rate for sparse cells and
  non-decreasing in the visible fraction (pooled adjacent violators); the v = 0 column apart;
  a factor per other vehicle kind; the detection latent's persistence ρ from consecutive
  frames of the same label track (bivariate normal, Owen's T).
- True-positive scores: a reference quantile table and probit shifts in range and visible
  fraction, alternating the shifts (least squares of the normal scores) with the table that
  makes the shifted mixture match the scores' distribution exactly; ρ = the lag-1 correlation
  of the residual normal scores of a label track.
- Localisation: bias and variance a + b r² of detection − truth per LiDAR axis
  (sim.fit.dt.fit_variance, maximum likelihood), the paper's pooled D_t, lag-1 correlations.
- False boxes: rates, run-length histogram, appear probability (boxes over frames inside runs),
  score tables and lag-1 correlation, range / bearing histograms, sizes.
- Head start (`head_start_of`, `fit_head_start`), linked by the life of a track (sim.fit.life): the
  RobMOT tracker (the detector's preset, variant robmot) is stepped over the real detections,
  and a Car label track has a head start of h frames when the track holding its first held
  detection was born h > 0 frames before the label's first frame (on unlabelled boxes of the
  car before KITTI's label begins). Per range bin of the label's first box (HEAD_START_EDGES):
  the share of label tracks with one and the lengths' quantile table (a bin with fewer than
  HEAD_START_MIN head starts takes the pooled table), capped at the longest seen. Label tracks
  that begin in frame 0 cannot show one and are left out. Only for a profile named after a
  tracker preset (casa, pointrcnn, pvrcnn, second); others get no head_start section.
"""
from __future__ import annotations

import math
import time
from dataclasses import replace
from pathlib import Path

import numpy as np
from scipy.special import ndtr

from robmot.config import PRESETS
from sim.base.errors import UserError
from sim.base.paths import REPO_ROOT
from sim.fit.detection import fit_detection
from sim.fit.duplicates import fit_duplicates
from sim.fit.false_boxes import fit_false_boxes
from sim.fit.head_start import fit_head_start, head_start_dontcare, head_start_of
from sim.fit.localisation import fit_localisation
from sim.fit.observations import DONTCARE, DUPLICATE, FALSE, OTHER, TRUE, VEHICLE_TYPES, collect
from sim.fit.persistence import fit_persistence
from sim.fit.scores import SCORE_RANGE_EDGES, SCORE_VISIBLE_EDGES, fit_scores
from sim.io import vendored
from sim.io.kitti import sequence_files, sequence_name
from sim.kitti.splits import label_sequences, resolve_split
from sim.sensor.fitted import FittedProfile, TrueScores


def fit_profile(labels_dir, det_dir, calib_dir=None, split: str = "train-minus-val",
                name: str | None = None, gate: float = 2.0, link_gate: float = 1.5,
                max_gap: int = 2, command: str = "", head_start_preset=None
                ) -> tuple[FittedProfile, dict]:
    """(profile, report) fitted on the split's sequences (a split name or a list).
    `head_start_preset`: the tracker preset the head start is linked with (None: the
    profile's name when it names a preset, else no head_start section; False: none)."""
    t0 = time.perf_counter()
    labels_dir = Path(labels_dir)
    calib_dir = Path(calib_dir) if calib_dir is not None else vendored.CALIB
    if not calib_dir.is_dir():
        raise UserError(f"{calib_dir}: calibration folder not found")
    if not gate > 0 or not link_gate > 0 or max_gap < 0:
        raise UserError("--gate and --link-gate: expected distances > 0 m; --max-gap >= 0")
    seqs = resolve_split(split, list(label_sequences(labels_dir)), str(labels_dir))
    have = {sequence_name(p) for p in sequence_files(det_dir, "detections")}
    missing = [s for s in seqs if s not in have]
    if missing:
        raise UserError(f"{det_dir}: no detections for sequence(s) {', '.join(missing)} of split "
                        f"{split} (pass --split with the sequences it has)")
    obs = collect(labels_dir, det_dir, calib_dir, seqs, gate)
    n_true = int((obs.d_class == TRUE).sum())
    if n_true < 10:
        raise UserError(f"{det_dir}: {n_true} detections matched a labelled Car within {gate:g} m "
                        f"on split {split}: nothing to fit (wrong calibration or folders?)")
    crop_y = float(math.ceil(np.abs(obs.d_xyz[:, 1]).max())) if len(obs.d_xyz) else 40.0
    detection, kind_n = fit_detection(obs, crop_y)
    d = np.flatnonzero(obs.d_class == TRUE)
    lab = obs.d_label[d]
    tables, counts_s, zs = fit_scores(obs.d_score[d], obs.l_r[lab], obs.l_v[lab])
    scores = TrueScores(range_edges_m=SCORE_RANGE_EDGES, visible_edges=SCORE_VISIBLE_EDGES,
                        quantiles=tables, n=counts_s,
                        persistence=fit_persistence([zs], obs.l_seq[lab], obs.l_frame[lab],
                                                    obs.l_id[lab]),
                        pairs=n_true)
    head_start = None
    preset = name or Path(det_dir).name
    if head_start_preset is not False:
        preset = head_start_preset or preset
        if preset in PRESETS:     # a detector the tracker has a preset for (casa, pointrcnn..)
            r0, head, where = head_start_of(det_dir, seqs, labels_dir, calib_dir, preset,
                                            return_where=True)
            head_start = fit_head_start(r0, head, preset,
                                        dontcare_share=head_start_dontcare(obs, head, where)[0])
    false_boxes, runs = fit_false_boxes(obs, link_gate, max_gap,
                                        exclude_head_start=head_start is not None)
    counts = {c: int((obs.d_class == k).sum()) for c, k in
              (("true", TRUE), ("other_vehicle", OTHER), ("duplicate", DUPLICATE),
               ("dontcare", DONTCARE), ("false", FALSE))}
    source = {
        "summary": f"fitted by robmot fit-profile on {len(seqs)} labelled KITTI sequences "
                   f"({obs.frames} frames, split {split}): {n_true} true positives",
        "command": command, "detections": _shown(det_dir), "labels": _shown(labels_dir),
        "calib": _shown(calib_dir), "split": split, "sequences": list(seqs),
        "frames": obs.frames, "label_boxes": {"Car": int((obs.l_kind == "Car").sum()), **kind_n},
        "detections_by_class": counts, "match_gate_m": gate,
        "truth_classes": list(VEHICLE_TYPES),
        "geometry": "sim.truth.kitti + sensor view: source, occlusion: height, 1440 bins",
        "false_runs": {"runs": runs["runs"], "ghost_runs": runs["ghost_runs"],
                       **({"head_start_runs_left_out": runs["head_start_runs"],
                           "head_start_boxes_left_out": runs["head_start_boxes"]}
                          if head_start is not None else {})}}
    prof = FittedProfile(name=name or Path(det_dir).name, source=source, detection=detection,
                         true_scores=scores, localisation=fit_localisation(obs, ndtr(zs)),
                         false_boxes=false_boxes, duplicates=fit_duplicates(obs),
                         head_start=head_start)
    report = {"seconds": time.perf_counter() - t0, "obs": obs, "runs": runs}
    return prof, report


def _shown(p) -> str:
    p = Path(p).resolve()
    try:
        return str(p.relative_to(REPO_ROOT.resolve()))
    except ValueError:
        return p.name


def derive_virconv(pv: FittedProfile) -> FittedProfile:
    """VirConv's profile from PV-RCNN's (both OpenPCDet, logit scores): the paper's VirConv D_t
    is about half of PV-RCNN's (appendix presets), so the position errors' variances are
    scaled by the presets' ratio per axis; it scores true positives 0.5 higher and emits a
    quarter fewer false boxes. Everything else is PV-RCNN's. Derived, not fitted."""
    kx = PRESETS["virconv"]["dt_var_x"] / PRESETS["pvrcnn"]["dt_var_x"]
    ky = PRESETS["virconv"]["dt_var_y"] / PRESETS["pvrcnn"]["dt_var_y"]
    loc = replace(pv.localisation, var_x_m2=pv.localisation.var_x_m2 * kx,
                  var_x_r2=pv.localisation.var_x_r2 * kx,
                  var_y_m2=pv.localisation.var_y_m2 * ky, var_y_r2=pv.localisation.var_y_r2 * ky,
                  dt_var_x=pv.localisation.dt_var_x * kx, dt_var_y=pv.localisation.dt_var_y * ky)
    ts = pv.true_scores
    floor = min(t[0] for row in ts.quantiles for t in row)
    shifted = tuple(tuple(tuple(max(floor, q + 0.5) for q in t) for t in row)
                    for row in ts.quantiles)
    fb = pv.false_boxes
    fb = replace(fb, clutter_per_frame=0.75 * fb.clutter_per_frame,
                 ghost_births_per_frame=0.75 * fb.ghost_births_per_frame,
                 dontcare_per_frame=0.75 * fb.dontcare_per_frame)
    source = {"summary": "derived from the PV-RCNN profile (VirConv has no detections in this "
                         "project): position error variances x (preset D_t ratio "
                         f"{kx:.3f} / {ky:.3f}), true-positive scores +0.5, false boxes x 0.75",
              "derived_from": pv.path and Path(pv.path).name or "pvrcnn",
              "pvrcnn_source": pv.source.get("summary", "")}
    return replace(pv, name="virconv", source=source, localisation=loc,
                   true_scores=replace(ts, quantiles=shifted), false_boxes=fb, path="")
