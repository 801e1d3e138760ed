"""RobMOT against its peers under control: `robmot reproduce peers` -> reports/peers.

Four trackers — `robmot` (the paper), `robmot-no-dt`, `castrack` (CasTrack online) and
`ab3dmot` — each with its own configuration for the detector (`tracker.preset`: RobMOT's
appendix preset, CasTrack's config/online/<det>_mot.yaml, AB3DMOT's one KITTI configuration),
nothing tuned, compared paired by seed:

- simulation, through the labelled detector profiles (data/profiles), two studies run with the
  study machinery (sim.study.run_study): scenarios/studies/peers_occlusion.yaml (drift and
  re-identification against occlusion length) and peers_stress.yaml (distant objects by range
  bin, ghost storm, dense traffic, the four detector profiles); paired differences from their
  results tables with sim.report.paired;
- real KITTI val (the project's own implementations, `robmot track --tracker T --preset DET`,
  beside the vendored reference outputs of CasTrack and AB3DMOT, scored as `robmot eval`
  does), and replays of val through each profile (sim.eval.sim_to_real.replay_folder), whose
  ranking of the trackers is set against the real one.

No ego poses on KITTI: every tracker runs in the sensor frame, as the references were run.
Rates (HOTA, MOTA, reid_rate, drift_coverage, ...) are in percent everywhere here, in memory and
in root/results.json (its `units` field); read_results converts one written before.
"""
from __future__ import annotations

import dataclasses
import json
import os
import time
import warnings
from pathlib import Path
from types import SimpleNamespace

from robmot.config import VARIANTS, preset
from sim.base.detectors import DETECTOR_NAMES, DETECTORS
from sim.base.paths import REPO_ROOT
from sim.base.pool import worker_pool
from sim.experiments.kitti_val import KEEP, eval_job, eval_record, val_sequences
from sim.experiments.sim_to_real import replay_folder
from sim.io import vendored
from sim.io.outdir import REPORT, REPRODUCE, staged
from sim.kitti.evaluate import KittiEvaluation
from sim.kitti.rows import compare_folders
from sim.kitti.track import build_writing, track_folder
from sim.metrics.units import UNITS, as_fractions, in_percent, is_rate, read_json, to_percent
from sim.report.data import load_results
from sim.report.occlusion import measure
from sim.report.paired import compare, coverage_note
from sim.report.stats import group_intervals, mean_ci, paired_difference
from sim.study.driver import run_study
from sim.study.spec import load_study
from sim.trackers import uses_robmot_config

TRACKERS = ("robmot", "robmot-no-dt", "castrack", "ab3dmot")
PEER_TRACKERS = ("castrack", "ab3dmot")
# real KITTI only, for context: the authors' code choices (retrospective output, not online),
# whose rows are the authors' C++'s (reports/kitti_real)
REAL_EXTRA = ("robmot-code",)
NAMES = {"robmot": "RobMOT", "robmot-no-dt": "RobMOT without D_t", "castrack": "CasTrack",
         "ab3dmot": "AB3DMOT", "robmot-code": "RobMOT, the authors' code choices"}
# our tracker -> (the reference folder, the detectors it has)
REFERENCES = {"castrack": ("castrack-online", DETECTORS), "ab3dmot": ("ab3dmot", ("casa",
                                                                              "pointrcnn"))}
STUDIES = ("peers_occlusion", "peers_stress")
WAIT = "source.actors.1.stops.0.wait"
PROFILE = "noise.profile"
OCC_METRICS = ("reid_rate", "drift_mean_m", "drift_coverage", "drift_at_reappearance_m",
               "HOTA", "IDSW")
STRESS = {"ghost_storm": ("HOTA", "IDSW", "ghost_tracks_confirmed", "MOTA"),
          "dense_traffic": ("HOTA", "IDSW", "ghost_tracks_confirmed", "MOTA"),
          "distant_objects": ("HOTA", "MOTA", "IDSW")}
BINS = ("0-30", "30-50", "50-inf")
REPLAY_SEEDS = 3
REPLAY_KEEP = ("HOTA", "MOTA", "IDSW")


NONE = {"mean": None, "half": None, "n": 0}


def _iv(ci) -> dict:
    return {"mean": ci.mean, "half": ci.half, "n": ci.n}


# ----------------------------------------------------------------------------------------
# real KITTI and replays (worker side)

def track(det_dir, out, tracker: str, detector: str, sequences, calib=None):
    """What `robmot track DET_DIR OUT --tracker T --preset DET --calib CALIB` runs on
    `sequences`: RobMOT's variants with the preset and the variant's switches, any other
    tracker with the detector as its preset, each with its writing defaults."""



    calib = calib or vendored.CALIB
    writing = build_writing(SimpleNamespace(tracker=tracker))
    if tracker in VARIANTS:
        return track_folder(det_dir, out, preset(detector, **VARIANTS[tracker]), calib, None,
                            writing, sequences=list(sequences))
    config = preset(detector) if uses_robmot_config(tracker) else None
    return track_folder(det_dir, out, config, calib, None, writing, sequences=list(sequences),
                        tracker=(tracker, {}, {"dt": 0.1, "preset": detector}))


def real_job(detector: str, tracker: str, root: str, sequences=None) -> dict:
    """One tracker on one detector's val files, scored overall and by range bin; the rows
    compared with the vendored reference where there is one."""
    t0 = time.perf_counter()
    seqs = _seqs(detector, sequences)
    folder = Path(root) / detector / "real" / tracker
    s = track(vendored.detections(detector), folder, tracker, detector, seqs)
    rec = {"kind": "ours", "detector": detector, "tracker": tracker, "rows": s.rows,
           **eval_record(eval_job(str(folder), list(seqs), True))}
    ref = REFERENCES.get(tracker)
    if ref and detector in ref[1]:
        t = compare_folders(folder, vendored.reference(ref[0], detector), sequences=seqs).total
        rec["reference_rows"] = {"reference": t.reference, "ours": t.ours, "missing": t.missing,
                                 "extra": t.extra, "conflicts": t.conflicts,
                                 "boxes_differ": t.boxes_differ}
    rec["wall_s"] = round(time.perf_counter() - t0, 2)
    return rec


def _seqs(detector: str, sequences=None) -> tuple[str, ...]:
    """Val for the detector (CasA without 0019), or the given subset of it."""
    val = val_sequences(detector)
    return val if sequences is None else tuple(s for s in val if s in set(sequences))


def reference_job(detector: str, tracker: str, sequences=None) -> dict:
    """A vendored reference output scored as `robmot eval` scores it."""
    t0 = time.perf_counter()
    folder = vendored.reference(REFERENCES[tracker][0], detector)
    rec = {"kind": "reference", "detector": detector, "tracker": tracker,
           **eval_record(eval_job(str(folder), list(_seqs(detector, sequences)), True))}
    rec["wall_s"] = round(time.perf_counter() - t0, 2)
    return rec


def replay_job(detector: str, seed: int, root: str, trackers=TRACKERS, sequences=None) -> dict:
    """Val replayed through the detector's profile (one seed), tracked by every tracker with
    its preset for that detector, scored against the replay's truth."""


    t0 = time.perf_counter()
    seqs = list(_seqs(detector, sequences))
    work = Path(root) / detector / f"replay{seed}"
    dets = replay_folder(detector, seqs, seed, work / "detections")
    scores = {}
    with KittiEvaluation(dets / "labels", ",".join(seqs), None) as ev:
        for t in trackers:
            out = work / t
            track(dets, out, t, detector, seqs)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")     # a sequence without rows is scored empty
                r = ev.evaluate(out, by_range=False)
            scores[t] = in_percent({k: float(r.combined.summary[k]) for k in REPLAY_KEEP})
    return {"kind": "replay", "detector": detector, "seed": seed, "scores": scores,
            "wall_s": round(time.perf_counter() - t0, 2)}


# ----------------------------------------------------------------------------------------
# the studies (driver side): the numbers the report reads from the results tables

def study_results(name: str, out: Path, workers: int, study_file=None):
    """Run one study (resumable, sim.study) into `out`; its results table (sim.report.data)."""
    study = load_study(study_file or REPO_ROOT / "scenarios" / "studies" / f"{name}.yaml")
    run_study(study, out, workers=workers, progress=False)
    return load_results(out)              # rates in percent


def _subset(res, **eq):
    return dataclasses.replace(res, rows=res.where(**eq))


def _diff(res, ref: str, other: str, metric: str, scenario=None) -> dict:
    """other − ref paired by (scenario, parameters, seed), sim.report.paired."""
    c = compare(res, ref, other, metric, scenario)
    d = _iv(c.diff)
    d["per_seed"] = {str(k): v for k, v in c.per_seed.items()}
    d["runs"] = c.n_runs
    if c.coverage is not None:
        d["coverage"] = list(c.coverage)                 # percent, as the rows
        d["coverage_note"] = coverage_note(c.reference, c.coverage[0], c.other, c.coverage[1])
    return d


def summarize_occlusion(res) -> dict:
    hidden, notes = measure(res, WAIT)
    waits = res.values(WAIT)
    cells = {}
    for m in OCC_METRICS:
        for (t, w), ci in group_intervals(res.rows, ("tracker", WAIT), m).items():
            cells.setdefault(t, {}).setdefault(str(w), {})[m] = _iv(ci)
    paired = {}
    for other in TRACKERS[1:]:
        for m in ("reid_rate", "drift_mean_m", "drift_at_reappearance_m", "HOTA"):
            # RobMOT − other (compare(ref=other, other=robmot))
            paired.setdefault(other, {}).setdefault("all", {})[m] = _diff(res, other, "robmot", m)
            for w in waits:
                paired[other].setdefault(str(w), {})[m] = _diff(_subset(res, **{WAIT: w}),
                                                               other, "robmot", m)
    return {"waits": [str(w) for w in waits],
            "hidden": {str(w): hidden.get(("occlusion_length", w), (None, None))[0]
                       for w in waits},
            "cells": cells, "paired": paired, "notes": notes,
            "seeds": len(res.values("seed")), "runs": len(res.rows)}


def summarize_stress(res) -> dict:
    profiles = res.values(PROFILE)
    scenarios = [s for s in STRESS if s in res.values("scenario")]
    cells = {}
    for scen in scenarios:
        metrics = list(STRESS[scen])
        if scen == "distant_objects":
            metrics += [f"{m}@{b}" for m in ("HOTA", "MOTA") for b in BINS]
        rows = res.where(scenario=scen)
        for m in metrics:
            for (t, p), ci in group_intervals(rows, ("tracker", PROFILE), m).items():
                cells.setdefault(scen, {}).setdefault(t, {}).setdefault(p, {})[m] = _iv(ci)
            for (t,), ci in group_intervals(rows, ("tracker",), m).items():
                cells[scen][t].setdefault("all", {})[m] = _iv(ci)
    paired = {}     # RobMOT − other: {other: {scenario|"all": {profile|"all": {metric: d}}}}
    for other in TRACKERS[1:]:
        for scen in scenarios + ["all"]:
            sres = res if scen == "all" else _subset(res, scenario=scen)
            metrics = ("HOTA", "MOTA", "IDSW") if scen == "all" else STRESS[scen]
            if scen == "distant_objects":
                metrics = metrics + tuple(f"{m}@{b}" for m in ("HOTA", "MOTA") for b in BINS)
            for p in profiles + ["all"]:
                pres = sres if p == "all" else _subset(sres, **{PROFILE: p})
                paired.setdefault(other, {}).setdefault(scen, {})[p] = {
                    m: _diff(pres, other, "robmot", m) for m in metrics}
    return {"profiles": profiles, "scenarios": scenarios, "cells": cells, "paired": paired,
            "seeds": len(res.values("seed")), "runs": len(res.rows)}


# ----------------------------------------------------------------------------------------
# driver

def run(root: Path, workers: int | None = None, progress=None, detectors=DETECTORS,
        replay_seeds: int = REPLAY_SEEDS, studies: dict | None = None, sequences=None) -> dict:
    """Everything into a new `root` (a marked folder, swapped in whole); the results (also
    root/results.json). `studies` {name: study file}, `detectors` and `sequences` (a subset
    of val, for the real runs and the replays) make a small configuration for the tests."""
    workers = workers or min(2, os.cpu_count() or 1)
    t0 = time.perf_counter()
    studies = studies if studies is not None else {s: None for s in STUDIES}
    with staged(Path(root), REPRODUCE, "--tracks") as tmp:
        sim = {}
        for name, path in studies.items():
            t1 = time.perf_counter()
            r = study_results(name, tmp / "sim" / name, workers, path)
            kind = "occlusion" if WAIT in r.params else "stress"
            sim[kind] = (summarize_occlusion if kind == "occlusion" else summarize_stress)(r)
            sim[kind]["study"] = name
            sim[kind]["wall_s"] = round(time.perf_counter() - t1, 1)
            if progress:
                progress(f"study {name}: {len(r.rows)} runs ({sim[kind]['wall_s']:.0f} s)")
        with worker_pool(workers) as pool:
            futs = [pool.submit(replay_job, d, k, str(tmp), TRACKERS, sequences)
                    for d in detectors for k in range(replay_seeds)]
            futs += [pool.submit(real_job, d, t, str(tmp), sequences)
                     for d in detectors for t in TRACKERS + REAL_EXTRA]
            futs += [pool.submit(reference_job, d, t, sequences)
                     for t, (_, dets) in REFERENCES.items() for d in dets if d in detectors]
            recs = []
            for f in futs:
                recs.append(f.result())
                if progress:
                    r = recs[-1]
                    what = (f"replay {r['detector']} seed {r['seed']}" if r["kind"] == "replay"
                            else f"{r['kind']} {r['detector']} {r['tracker']} HOTA "
                                 f"{r['summary']['HOTA']:.2f}")
                    progress(f"[{len(recs):2d}/{len(futs)}] {what} ({r['wall_s']:.0f} s)")
        res = {"sim": sim, "real": [r for r in recs if r["kind"] != "replay"],
               "replay": [r for r in recs if r["kind"] == "replay"],
               "detectors": list(detectors), "replay_seeds": replay_seeds,
               "wall_s": round(time.perf_counter() - t0, 1), "workers": workers,
               "units": dict(UNITS)}
        (tmp / "results.json").write_text(json.dumps(res, indent=1) + "\n")
    return res


def read_results(path) -> dict:
    """The results of run() back from its results.json (write_report on them writes the report
    the run wrote). One written before rates were percent (no `units` field: fractions) is
    converted: the real and replay scores, and in the studies' summaries every interval and
    paired difference of a rate (mean, half-width, per seed) and the drift coverages."""
    return read_json(path, _in_percent)


def _in_percent(data: dict) -> dict:
    return {**data, "real": [eval_record(r) for r in data["real"]],
            "replay": [{**r, "scores": in_percent(r["scores"])} for r in data["replay"]],
            "sim": _summary_in_percent(data["sim"]), "units": dict(UNITS)}


def _summary_in_percent(obj, rate: bool = False):
    """summarize_occlusion / summarize_stress output of fractions, in percent."""
    if isinstance(obj, dict):
        if "mean" in obj and "half" in obj:      # an interval or a paired difference
            out = dict(obj)
            if rate:
                out["mean"], out["half"] = to_percent(obj["mean"]), to_percent(obj["half"])
                if "per_seed" in obj:
                    out["per_seed"] = {k: to_percent(v) for k, v in obj["per_seed"].items()}
            if obj.get("coverage") is not None:
                out["coverage"] = [to_percent(c) for c in obj["coverage"]]
            return out
        return {k: _summary_in_percent(v, is_rate(k)) for k, v in obj.items()}
    return obj


# ----------------------------------------------------------------------------------------
# numbers derived for the report (also what the tests recompute)

def real(res, detector: str, tracker: str, kind: str = "ours") -> dict | None:
    return next((r for r in res["real"] if (r["kind"], r["detector"], r["tracker"])
                 == (kind, detector, tracker)), None)


def replay_scores(res, detector: str, tracker: str, metric: str = "HOTA") -> dict:
    """{seed: score} of a tracker on the replays of one detector."""
    return {r["seed"]: r["scores"][tracker][metric] for r in res["replay"]
            if r["detector"] == detector and tracker in r["scores"]}


def replay_diff(res, detector: str, a: str, b: str, metric: str = "HOTA") -> dict:
    """a − b on the replays, paired by seed (mean ± 95 % interval over seeds)."""
    return _iv(paired_difference(replay_scores(res, detector, a, metric),
                                 replay_scores(res, detector, b, metric)))


def ranking(scores: dict) -> list[str]:
    """Trackers from best to worst (ties kept in TRACKERS order)."""
    return sorted(scores, key=lambda t: (-scores[t], TRACKERS.index(t)))


def rank_flips(res, detector: str) -> list[tuple[str, str]]:
    """Pairs (a, b) that real KITTI ranks a above b and the replays (mean HOTA) b above a."""
    realh = {t: real(res, detector, t)["summary"]["HOTA"] for t in TRACKERS
             if real(res, detector, t)}
    reph = {t: mean_ci(replay_scores(res, detector, t).values()).mean for t in realh}
    out = []
    for i, a in enumerate(TRACKERS):
        for b in TRACKERS[i + 1:]:
            if a in realh and b in realh and reph[a] is not None and reph[b] is not None:
                if (realh[a] - realh[b]) * (reph[a] - reph[b]) < 0:
                    out.append((a, b) if realh[a] > realh[b] else (b, a))
    return out


# ----------------------------------------------------------------------------------------
# report

def write_report(res: dict, out: Path, command: str) -> Path:
    out = Path(out)
    with staged(out, REPORT, "--out") as tmp:
        figs = {}
        if "occlusion" in res["sim"]:
            figs["occlusion"] = _fig_occlusion(res["sim"]["occlusion"],
                                               tmp / "fig_occlusion.png").name
        if "stress" in res["sim"] and "distant_objects" in res["sim"]["stress"]["scenarios"]:
            figs["range"] = _fig_range(res["sim"]["stress"], tmp / "fig_range.png").name
        if res["real"]:
            figs["kitti"] = _fig_kitti(res, tmp / "fig_kitti.png").name
        (tmp / "README.md").write_text("\n".join(_sections(res, command, figs)) + "\n",
                                       encoding="utf-8")
    return out / "README.md"


def _minutes(s: float) -> str:
    m = max(1, round(s / 60))
    return f"{m} minute{'s' if m != 1 else ''}"


def _f(v, pct=False, digits=None) -> str:
    """A number; a rate (pct: in percent) with 1 decimal, anything else 2, unless digits."""
    if v is None:
        return "–"
    return f"{v:.{(1 if pct else 2) if digits is None else digits}f}"


def _ci(d: dict, pct=False, digits=None, sign=False) -> str:
    """'mean ± half' (a rate, pct: in points, 1 decimal unless digits)."""
    if d is None or d.get("mean") is None:
        return "n/a"
    dg = (1 if pct else 2) if digits is None else digits
    m = f"{d['mean']:+.{dg}f}" if sign else f"{d['mean']:.{dg}f}"
    return m if d.get("half") is None else f"{m} ± {d['half']:.{dg}f}"


def _verdict(d: dict, higher_better=True) -> str:
    """'RobMOT better' / 'peer better' / 'no measurable difference' for RobMOT − peer."""
    if d is None or d.get("mean") is None:
        return "n/a"
    if d.get("half") is None:
        return "one seed"
    lo, hi = d["mean"] - d["half"], d["mean"] + d["half"]
    if lo > 0:
        return "RobMOT higher" if higher_better is None else \
            ("RobMOT better" if higher_better else "RobMOT worse")
    if hi < 0:
        return "RobMOT lower" if higher_better is None else \
            ("RobMOT worse" if higher_better else "RobMOT better")
    return "not measurable"


def _pct_metric(m: str) -> bool:
    return m.split("@")[0] in ("HOTA", "MOTA", "IDF1", "DetA", "AssA", "reid_rate",
                               "drift_coverage")


def _sections(res: dict, command: str, figs: dict) -> list[str]:
    dets = res["detectors"]
    L = ["# RobMOT against its peers: CasTrack and AB3DMOT under control", "",
         f"Regenerate: `{command}` (about {_minutes(res['wall_s'])} on {res['workers']} "
         "processes; deterministic). The tracks, the study folders and `results.json` stay in "
         "`out/peers`.", "",
         "Four trackers, each with **its own configuration for the detector** and nothing tuned: "
         "`robmot` (the paper's formulation, its appendix preset), `robmot-no-dt` (the same "
         "without D_t), `castrack` (CasTrack online, the project's implementation of its "
         "authors' code with its shipped `config/online/<det>_mot.yaml`) and `ab3dmot` "
         "(AB3DMOT, its authors' code's one KITTI configuration, used for every detector). "
         "In simulation the detector is the labelled profile fitted on KITTI train-minus-val "
         "(`data/profiles`), its preset coupled (`couple: {noise.profile: tracker.preset}`). "
         "Every comparison is paired by seed (a seed fixes the truth and the detections, so "
         "the trackers see the same boxes): per seed the difference, then mean ± 95 % "
         "Student-t interval over the seeds (`sim/report/paired.py`); a difference counts "
         "only when its interval excludes zero.", "",
         "**Conditions.** No ego poses on KITTI (the repository has no oxts): every tracker "
         "runs in the sensor frame, CasTrack with identity poses as its reference was run; "
         "in simulation every tracker gets the testbed's ego pose. CasA is scored without "
         "val sequence 0019, which its files lack. The peers run as their references were "
         "run: CasTrack online with its per-detector config (its last frame not written, as "
         "its reader never tracks it), AB3DMOT with its KITTI configuration on detections "
         "with score > 0. KITTI scores are `robmot eval`'s (TrackEval Kitti2DBox, Car, 2D "
         "image boxes); simulation scores are the testbed's BEV metrics.", ""]
    L += _claims(res)
    if "occlusion" in res["sim"]:
        L += _occlusion_section(res["sim"]["occlusion"], figs.get("occlusion"))
    else:
        L += ["## Drift and re-identification against occlusion length", "",
              "*Missing: the occlusion study did not run in this configuration.*", ""]
    if "stress" in res["sim"]:
        L += _stress_sections(res["sim"]["stress"], figs.get("range"))
    if res["real"]:
        L += _kitti_section(res, dets, figs.get("kitti"))
    return L


def _claims(res: dict) -> list[str]:
    L = ["## The paper's comparative claims against the testbed", ""]
    occ = res["sim"].get("occlusion")
    if occ:
        p = occ["paired"]["castrack"]["all"]
        reid, drift, at = p["reid_rate"], p["drift_mean_m"], p["drift_at_reappearance_m"]
        cov = drift.get("coverage") or [None, None]
        ct_cov, rm_cov = cov[0], cov[1]
        long_w = [w for w in occ["waits"] if (occ["hidden"].get(w) or 0) > 0]
        per_w = [(occ["hidden"][w], occ["paired"]["castrack"][w]["reid_rate"]) for w in long_w]
        wins = sum(1 for _, d in per_w if _verdict(d) == "RobMOT better")
        L += ["**1. \"CasTrack's state estimate drifts for occluded objects, and RobMOT "
              "recovers them.\"** (peers_occlusion: a parked car hidden for "
              f"{min(h for h, _ in per_w)}–{max(h for h, _ in per_w)} frames, CasA profile, "
              f"{occ['seeds']} seeds, RobMOT − CasTrack)", "",
              f"- Re-identification after the occlusion: RobMOT − CasTrack "
              f"**{_ci(reid, True, 0, True)} points** over all lengths "
              f"({_verdict(reid)}); measurable at {wins} of {len(per_w)} occlusion lengths. "
              f"CasTrack re-identifies {_rate(occ, 'castrack')} of the episodes, RobMOT "
              f"{_rate(occ, 'robmot')}.",
              f"- Coasting drift while hidden: RobMOT − CasTrack {_ci(drift, sign=True)} m "
              f"({_verdict(drift, False)}); CasTrack keeps a track over "
              f"{_f(ct_cov, True, 0)} % of the hidden frames, RobMOT {_f(rm_cov, True, 0)} % "
              f"({drift.get('coverage_note') or COMPARABLE}). "
              "At reappearance (the prior's error where a track "
              f"is still alive): {_ci(at, sign=True)} m.",
              f"- **Verdict**: {_claim1(reid, drift, ct_cov, rm_cov)}", ""]
    st = res["sim"].get("stress")
    L += ["**2. \"RobMOT beats CasTrack and AB3DMOT on every detector.\"** HOTA, RobMOT − peer "
          "[points]: simulation (peers_stress: distant objects, ghost storm, dense traffic "
          "pooled per seed), replays of KITTI val (paired by seed) and real KITTI val (one "
          "deterministic number per detector, no interval).", "",
          "| peer | detector | simulation | replay of val | real KITTI val |",
          "|---|---|---|---|---|"]
    tally = {}
    for peer in PEER_TRACKERS:
        for d in res["detectors"]:
            sim_d = st["paired"][peer]["all"].get(d, {}).get("HOTA") if st else None
            rep = replay_diff(res, d, "robmot", peer) if res["replay"] else None
            r_a, r_b = real(res, d, "robmot"), real(res, d, peer)
            rd = None if not (r_a and r_b) else r_a["summary"]["HOTA"] - r_b["summary"]["HOTA"]
            v = [_verdict(sim_d), _verdict(rep), "–" if rd is None else
                 ("RobMOT better" if rd > 0 else "RobMOT worse")]
            for src, vv in zip(("sim", "replay", "real"), v, strict=False):
                tally.setdefault((peer, src), []).append(vv)
            L.append(f"| {NAMES[peer]} | {DETECTOR_NAMES[d]} | {_ci(sim_d, True, 1, True)} "
                     f"({v[0]}) | {_ci(rep, True, 1, True)} ({v[1]}) | "
                     f"{'–' if rd is None else f'{rd:+.2f}'} ({v[2]}) |")
    L.append("")
    for peer in PEER_TRACKERS:
        parts = []
        for src, what in (("sim", "simulation"), ("replay", "replays"), ("real", "real KITTI")):
            vs = tally.get((peer, src), [])
            parts.append(f"{what}: better on {vs.count('RobMOT better')} of {len(vs)}, worse "
                         f"on {vs.count('RobMOT worse')}")
        whole = all(tally.get((peer, s), []).count("RobMOT better") == len(res["detectors"])
                    for s in ("sim", "replay", "real"))
        L.append(f"- **Against {NAMES[peer]}** — {'; '.join(parts)}. The claim is "
                 f"{'supported' if whole else 'not supported as stated'} "
                 f"{'on every detector and every source' if whole else '(see where above)'}.")
        code = [(d, real(res, d, "robmot-code"), real(res, d, peer)) for d in res["detectors"]]
        code = [(d, a["summary"]["HOTA"] - b["summary"]["HOTA"]) for d, a, b in code if a and b]
        if code:
            L.append("  With the authors' code choices instead (`robmot-code`, retrospective "
                     "output, not online; real KITTI only): "
                     + ", ".join(f"{DETECTOR_NAMES[d]} {x:+.2f}" for d, x in code)
                     + f" HOTA — better on {sum(x > 0 for _, x in code)} of {len(code)}.")
    L.append("")
    return L


COMPARABLE = "comparable coverage: the drifts are read as they are"


def _rate(occ, t) -> str:
    vals = [occ["cells"][t][w]["reid_rate"]["mean"] for w in occ["waits"]
            if occ["cells"].get(t, {}).get(w, {}).get("reid_rate", {}).get("mean") is not None]
    if not vals:
        return "n/a"
    return f"{min(vals):.0f}–{max(vals):.0f} %"


def _claim1(reid, drift, ct_cov, rm_cov) -> str:
    rec = _verdict(reid) == "RobMOT better"
    drift_txt = ("the drift figure is " + ("reproduced" if _verdict(drift, False) ==
                                           "RobMOT better" else "not reproduced") +
                 ": over the hidden frames it coasts CasTrack's drift is " +
                 ("smaller than RobMOT's" if _verdict(drift, False) == "RobMOT worse" else
                  "larger than RobMOT's" if _verdict(drift, False) == "RobMOT better" else
                  "not measurably different from RobMOT's"))
    return (("supported for re-identification: RobMOT recovers hidden cars that CasTrack "
             "loses; " if rec else "re-identification does not separate the two here; ")
            + drift_txt + ".")


def _occlusion_section(occ: dict, fig) -> list[str]:
    L = ["## Drift and re-identification against occlusion length", "",
         f"`scenarios/studies/{occ['study']}.yaml` ({occ['runs']} runs): the parked car of "
         "`occlusion_length` hidden by a van that stops in front of it for 0–8 s; the hidden "
         "frames are measured from the sensor's evaluable mask. CasA profile, each tracker's "
         f"CasA configuration, {occ['seeds']} seeds, mean ± 95 % interval. Re-identified: "
         "the car is reported under its old id after the occlusion. Drift: the coasting "
         "track's BEV distance from the hidden car over the hidden frames it covers, with "
         "that coverage.", ""]
    if fig:
        L += [f"![drift and re-identification against occlusion length]({fig})", ""]
    L += ["| hidden frames | tracker | re-identified [%] | drift [m] | coverage [%] | at "
          "reappearance [m] | HOTA |", "|---|---|---|---|---|---|---|"]
    for w in occ["waits"]:
        for t in TRACKERS:
            c = occ["cells"].get(t, {}).get(w)
            if not c:
                continue
            L.append(f"| {occ['hidden'][w]} | {NAMES[t]} | {_ci(c['reid_rate'], True, 0)} | "
                     f"{_ci(c['drift_mean_m'])} | {_ci(c['drift_coverage'], True, 0)} | "
                     f"{_ci(c['drift_at_reappearance_m'])} | {_ci(c['HOTA'], True)} |")
    L += ["", "Paired RobMOT − other, per occlusion length (re-identification in points, drift "
          "in m; † drift at very different coverage):", "",
          "| hidden frames | vs | re-identified | drift | at reappearance |",
          "|---|---|---|---|---|"]
    for w in occ["waits"] + ["all"]:
        for o in TRACKERS[1:]:
            p = occ["paired"][o][w]
            dag = " †" if p["drift_mean_m"].get("coverage_note") else ""
            L.append(f"| {'all' if w == 'all' else occ['hidden'][w]} | {NAMES[o]} | "
                     f"{_ci(p['reid_rate'], True, 0, True)} | "
                     f"{_ci(p['drift_mean_m'], sign=True)}{dag} | "
                     f"{_ci(p['drift_at_reappearance_m'], sign=True)} |")
    notes = {p["drift_mean_m"]["coverage_note"] for o in TRACKERS[1:]
             for p in [occ["paired"][o]["all"]] if p["drift_mean_m"].get("coverage_note")}
    L += [""] + [f"† {n}." for n in sorted(notes)] + ([""] if notes else [])
    return L + occ["notes"] + ([""] if occ["notes"] else [])


def _stress_sections(st: dict, fig) -> list[str]:
    L = []
    profs = st["profiles"]
    if "distant_objects" in st["scenarios"]:
        c = st["cells"]["distant_objects"]
        L += ["## Distant objects: MOTA and HOTA by range bin", "",
              f"`scenarios/studies/{st['study']}.yaml`, `distant_objects` (range bins by truth "
              f"distance), the four profiles pooled per seed ({st['seeds']} seeds), mean ± 95 % "
              "interval; then RobMOT − peer paired by seed, per bin.", ""]
        if fig:
            L += [f"![MOTA and HOTA by range bin]({fig})", ""]
        L += ["| tracker | " + " | ".join(f"HOTA {b} m" for b in BINS) + " | "
              + " | ".join(f"MOTA {b} m" for b in BINS) + " |", "|---|" + "---|" * 6]
        for t in TRACKERS:
            a = c[t]["all"]
            L.append(f"| {NAMES[t]} | " + " | ".join(
                _ci(a.get(f"{m}@{b}"), True) for m in ("HOTA", "MOTA") for b in BINS) + " |")
        for o in TRACKERS[1:]:
            p = st["paired"][o]["distant_objects"]["all"]
            L.append(f"| RobMOT − {NAMES[o]} | " + " | ".join(
                f"**{_ci(p[f'{m}@{b}'], True, 1, True)}**" for m in ("HOTA", "MOTA")
                for b in BINS) + " |")
        L += ["", "Per detector profile, RobMOT − peer, HOTA by bin [points]:", "",
              "| vs | profile | " + " | ".join(f"{b} m" for b in BINS) + " |",
              "|---|---|" + "---|" * 3]
        for o in PEER_TRACKERS:
            for p in profs:
                pp = st["paired"][o]["distant_objects"][p]
                L.append(f"| {NAMES[o]} | {DETECTOR_NAMES[p]} | " + " | ".join(
                    _ci(pp[f"HOTA@{b}"], True, 1, True) for b in BINS) + " |")
        L.append("")
    for scen in ("ghost_storm", "dense_traffic"):
        if scen not in st["scenarios"]:
            continue
        c = st["cells"][scen]
        L += [f"## {'Ghost storm' if scen == 'ghost_storm' else 'Dense traffic'}: ghost "
              "tracks, IDSW, HOTA", "",
              f"`{scen}`, per detector profile, {st['seeds']} seeds, mean ± 95 % interval "
              "(ghost tracks: tracks confirmed — for CasTrack, written at least once — on "
              "false boxes, per run).", "",
              "| profile | tracker | HOTA | MOTA | IDSW | ghost tracks |",
              "|---|---|---|---|---|---|"]
        for p in profs + ["all"]:
            for t in TRACKERS:
                a = c[t].get(p)
                if a:
                    L.append(f"| {'all' if p == 'all' else DETECTOR_NAMES[p]} | {NAMES[t]} | "
                             f"{_ci(a['HOTA'], True)} | {_ci(a['MOTA'], True)} | "
                             f"{_ci(a['IDSW'], digits=1)} | "
                             f"{_ci(a['ghost_tracks_confirmed'], digits=1)} |")
        L += ["", "RobMOT − peer, paired by seed:", "",
              "| vs | profile | HOTA | MOTA | IDSW | ghost tracks |", "|---|---|---|---|---|---|"]
        for o in TRACKERS[1:]:
            for p in profs + ["all"]:
                pp = st["paired"][o][scen][p]
                L.append(f"| {NAMES[o]} | {'all' if p == 'all' else DETECTOR_NAMES[p]} | "
                         f"{_ci(pp['HOTA'], True, 1, True)} | {_ci(pp['MOTA'], True, 1, True)} | "
                         f"{_ci(pp['IDSW'], digits=1, sign=True)} | "
                         f"{_ci(pp['ghost_tracks_confirmed'], digits=1, sign=True)} |")
        L.append("")
    return L


def _kitti_section(res: dict, dets, fig) -> list[str]:
    L = ["## Real KITTI val and its replays", "",
         "Real: `robmot track data/kitti/detections/DET OUT --tracker T --preset DET --calib "
         "data/kitti/calib` on val, scored as `robmot eval` does; beside it the vendored "
         "reference outputs of CasTrack's and AB3DMOT's own code (`data/kitti/reference/"
         "castrack-online`, `ab3dmot`), scored the same way. HOTA / MOTA in %, IDSW.", ""]
    if fig:
        L += [f"![real KITTI val and its replays]({fig})", ""]
    L += ["| tracker | " + " | ".join(DETECTOR_NAMES[d] for d in dets) + " |",
          "|---|" + "---|" * len(dets)]
    for t in TRACKERS + REAL_EXTRA:
        if not any(real(res, d, t) for d in dets):
            continue
        L.append(f"| `{t}` | " + " | ".join(_hmi(real(res, d, t)) for d in dets) + " |")
        if t in REFERENCES:
            L.append(f"| {NAMES[t]} reference | " + " | ".join(
                _hmi(real(res, d, t, "reference")) for d in dets) + " |")
    L += ["", "Rows of the project's implementations against the references (`sim.eval.rows`: "
          "same frame, centre, 2D box, ids one to one):", ""]
    for t in PEER_TRACKERS:
        parts, worst = [], 0.0
        for d in dets:
            r, ref = real(res, d, t), real(res, d, t, "reference")
            rr = r and r.get("reference_rows")
            if rr and ref:
                dh = r["summary"]["HOTA"] - ref["summary"]["HOTA"]
                same = [k for k in ("MOTA", "IDSW", "FP", "FN", "IDF1")
                        if r["summary"][k] == ref["summary"][k]]
                # the largest difference of any score, as before in the scores' own scale
                # (fractions: the fifth decimal of HOTA), not in points
                a, b = as_fractions(r["summary"]), as_fractions(ref["summary"])
                worst = max(worst, max(abs(a[k] - b[k]) for k in KEEP))
                parts.append(f"{DETECTOR_NAMES[d]} {rr['reference']:,} rows: {rr['missing']} "
                             f"missing, {rr['extra']} extra, {rr['conflicts']} conflicting, "
                             f"HOTA {dh:+.4f} points"
                             + ("" if len(same) == 5 else f" (MOTA etc. differ: {same})"))
        if parts:
            tail = (". Every score equal." if worst == 0 else
                    f". Largest difference of any score {worst:.1e} (MOTA, IDSW, FP, FN, IDF1 "
                    "equal): the reference files carry 2D boxes to 4 decimals, ours to 6, "
                    "which moves the localisation scores (LocA, MOTP) and HOTA in the fifth "
                    "decimal.")
            L.append(f"- `{t}`: " + "; ".join(parts) + tail)
    L += ["- AB3DMOT's reference exists for CasA and PointRCNN only; on PV-RCNN and SECOND the "
          "column is the project's implementation alone (the same KITTI configuration).", ""]
    if res["replay"]:
        L += [f"**Replays of val** (`sim.eval.sim_to_real.replay_folder`: the val labels as "
              f"truth through each labelled profile, as `robmot sim-to-real` builds them), "
              f"{res['replay_seeds']} seeds, HOTA mean ± 95 % interval [%], scored against the "
              "replay's truth; ranking best to worst, real against replay:", "",
              "| detector | " + " | ".join(NAMES[t] for t in TRACKERS)
              + " | real ranking | replay ranking | pairs ordered differently |",
              "|---|" + "---|" * (len(TRACKERS) + 3)]

        n_flip = 0
        for d in dets:
            rep = {t: mean_ci(replay_scores(res, d, t).values()) for t in TRACKERS}
            realh = {t: real(res, d, t)["summary"]["HOTA"] for t in TRACKERS}
            flips = rank_flips(res, d)
            n_flip += len(flips)
            L.append(f"| {DETECTOR_NAMES[d]} | " + " | ".join(
                _ci(_iv(rep[t]), True) for t in TRACKERS) + " | "
                + " > ".join(NAMES[t] for t in ranking(realh)) + " | "
                + " > ".join(NAMES[t] for t in ranking({t: rep[t].mean for t in TRACKERS}))
                + " | " + (", ".join(
                    f"{NAMES[a]} above {NAMES[b]} on real ({realh[a] - realh[b]:+.2f}), "
                    f"below on the replay ({_ci(replay_diff(res, d, a, b), True, 1, True)}, "
                    f"{_measurable(replay_diff(res, d, a, b))})"
                    for a, b in flips) or "none") + " |")
        L += ["", f"The replays rank the four trackers as real KITTI does on "
              f"{sum(not rank_flips(res, d) for d in dets)} of {len(dets)} detectors; "
              f"{n_flip} pair{'s' if n_flip != 1 else ''} of trackers "
              f"{'are' if n_flip != 1 else 'is'} ordered differently (listed above).", ""]
    return L


def _measurable(d: dict) -> str:
    return "measurable" if _verdict(d) not in ("not measurable", "n/a", "one seed") \
        else "not measurable"


def _hmi(r) -> str:
    if not r:
        return "–"
    s = r["summary"]
    return f"{s['HOTA']:.2f} / {s['MOTA']:.2f} / {s['IDSW']}"


# ----------------------------------------------------------------------------------------
# figures

_COLORS = {"robmot": "C0", "robmot-no-dt": "C9", "castrack": "C3", "ab3dmot": "C2"}


def _plt():
    import matplotlib  # here, not at the top: matplotlib is slow to import (start-up)

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # optional: matplotlib (the testbed extra)

    return plt


def _fig_occlusion(occ: dict, path: Path) -> Path:
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.4), dpi=90)
    for ax, m, lab in ((axes[0], "reid_rate", "re-identified [%]"),
                       (axes[1], "drift_mean_m", "coasting drift [m]")):
        for j, t in enumerate(TRACKERS):
            pts = [(occ["hidden"][w] + (j - 1.5) * 0.8, occ["cells"][t][w][m])
                   for w in occ["waits"] if occ["cells"].get(t, {}).get(w, {}).get(m, {})
                   .get("mean") is not None]
            if not pts:
                continue
            x = [p[0] for p in pts]
            y = [p[1]["mean"] for p in pts]
            e = [p[1]["half"] or 0 for p in pts]
            ax.errorbar(x, y, yerr=e, marker="o", ms=3, capsize=2, color=_COLORS[t],
                        label=NAMES[t])
        ax.set_xlabel("hidden frames")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.suptitle("a parked car hidden by a stopping van (CasA profile; mean ± 95 % over "
                 "seeds)", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _fig_range(st: dict, path: Path) -> Path:
    plt = _plt()
    c = st["cells"]["distant_objects"]
    fig, axes = plt.subplots(1, 2, figsize=(9, 3.2), dpi=90, sharey=True)
    for ax, m in zip(axes, ("HOTA", "MOTA"), strict=False):
        for j, t in enumerate(TRACKERS):
            v = [c[t]["all"].get(f"{m}@{b}", NONE) for b in BINS]
            ax.errorbar([i + (j - 1.5) * 0.08 for i in range(len(BINS))],
                        [x["mean"] or 0 for x in v],
                        yerr=[x["half"] or 0 for x in v], marker="o", ms=3,
                        capsize=2, color=_COLORS[t], label=NAMES[t])
        ax.set_xticks(range(len(BINS)), [f"{b} m" for b in BINS])
        ax.set_title(f"distant_objects: {m} by range", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("%")
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _fig_kitti(res: dict, path: Path) -> Path:
    plt = _plt()
    dets = res["detectors"]
    fig, ax = plt.subplots(figsize=(8, 3.2), dpi=90)
    w = 0.2
    for j, t in enumerate(TRACKERS):
        xs = [i + (j - 1.5) * w for i in range(len(dets))]
        ax.bar(xs, [real(res, d, t)["summary"]["HOTA"] for d in dets], w * 0.9,
               color=_COLORS[t], label=NAMES[t])
        if res["replay"]:
            reps = [mean_ci(replay_scores(res, d, t).values()) for d in dets]
            ax.errorbar(xs, [r.mean for r in reps], yerr=[r.half or 0 for r in reps],
                        fmt="k_", ms=10, capsize=2, lw=1)
    ax.set_xticks(range(len(dets)), [DETECTOR_NAMES[d] for d in dets])
    ax.set_ylabel("HOTA [%]")
    ax.set_ylim(40, 100)
    ax.set_title("KITTI val: bars real, black marks the replays (mean ± 95 %)", fontsize=9)
    ax.legend(fontsize=7, ncol=4, loc="lower center")
    ax.grid(alpha=0.3, axis="y")
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
