"""The paper's KITTI validation tables, reproduced on the vendored real detections.

For each of the four detectors with files here (CasA, PointRCNN, PV-RCNN, SECOND) and each
tracker variant below, track the KITTI val sequences with the paper's appendix preset (no
tuning), score them with ``robmot eval`` (TrackEval Kitti2DBox, Car), and score the reference
outputs of the authors' C++, CasTrack and AB3DMOT on the same files the same way. Then estimate
D_t from the training labels as ``robmot calibrate`` does, and write the report (Markdown + one
figure) with the paper's Tables ref_analysis and w_wo_track_val beside the measured numbers.

Runs are independent jobs on a process pool; each worker prepares the val labels once.
"""
from __future__ import annotations

import hashlib
import json
import os
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robmot.config import PRESETS, preset
from robmot.config import VARIANTS as CONFIG_VARIANTS
from sim.base.detectors import DETECTOR_NAMES, DETECTORS
from sim.base.pool import worker_pool
from sim.experiments.kitti_val import (
    GATE_M,
    eval_job,
    eval_record,
    records_in_percent,
    val_sequences,
)
from sim.experiments.kitti_val import delta as _delta
from sim.experiments.kitti_val import pct as _pct
from sim.fit.calibrate import calibrate_folders
from sim.io import vendored
from sim.io.kitti import read_bytes, sequence_files, sequence_name
from sim.io.outdir import REPORT, REPRODUCE, staged
from sim.kitti import paper
from sim.kitti.rows import compare_folders
from sim.kitti.track import CODE_WRITING, Writing, track_folder
from sim.metrics.units import UNITS, read_json

# name -> (what it is, TrackerConfig overrides on top of the detector's preset, how
# `robmot track` writes: None = as every variant but robmot-code does, "code" = as the C++)
_CODE = dict(CONFIG_VARIANTS["robmot-code"])
VARIANTS: dict[str, tuple[str, dict, str | None]] = {
    "robmot": ("the paper's formulation (online)", {}, None),
    "robmot-code": ("all of the authors' code choices (its rows, exactly)", _CODE, "code"),
    "output=retrospective": ("code choice alone: retrospective output",
                             {"output": "retrospective"}, None),
    "validity_score=code": ("code choice alone: max(s, 1) in the validity score",
                            {"validity_score": "code"}, None),
    "association=greedy": ("code choice alone: greedy association",
                           {"association": "greedy"}, None),
    "report_box=detection": ("code choice alone: report the detection box",
                             {"report_box": "detection"}, None),
    "bounds=code": ("code choice alone: drop score < α_conf, match distance < σ",
                    {"bounds": "code"}, None),
    "writing=code": ("code choice alone: track the bottom-face centre, write the C++'s rows "
                     "(LiDAR 0 < x < 120, −120 < y < 120, box in the image) and projected 2D "
                     "boxes", {},
                     "code"),
    "robmot-no-dt": ("robmot without D_t", {"use_dt_noise": False}, None),
    "robmot-code-no-dt": ("robmot-code without D_t", {**_CODE, "use_dt_noise": False}, "code"),
    "robmot-no-validity": ("robmot without the validity mechanism (score threshold + max age)",
                           {"use_validity": False}, None),
    "robmot-code-no-validity": ("robmot-code without the validity mechanism",
                                {**_CODE, "use_validity": False}, "code"),
}
# also scored in 3D (AB3DMOT's KITTI 3D MOT evaluation, sim.kitti.eval3d; the authors' C++
# rows carry no 3D box)
THREE_D = ("robmot", "robmot-code", "castrack-online", "ab3dmot")
BY_RANGE = ("robmot", "robmot-code", "castrack-online")   # also scored per range bin (the C++'s
# rows are robmot-code's, row for row: its bins are robmot-code's)
# reference outputs: folder name -> (shown as, detectors it has)
PEERS: dict[str, tuple[str, tuple[str, ...]]] = {
    "authors-cpp": ("authors' C++", DETECTORS),
    "castrack-online": ("CasTrack (online)", DETECTORS),
    "ab3dmot": ("AB3DMOT", ("casa", "pointrcnn")),
}
@dataclass(frozen=True)
class Job:
    kind: str          # "tracker" | "peer"
    detector: str
    name: str          # variant or peer folder name


# ----------------------------------------------------------------------------------------
# worker side

def track_job(job: Job, tracks_root: str) -> dict:
    """Track one variant (a tracker job) into tracks_root/<detector>/<variant>; a peer job
    only names its reference folder. Returns the job's record so far, with the folder to
    score and `eval_key`, the fingerprint of what the scoring reads."""
    t0 = time.perf_counter()
    seqs = val_sequences(job.detector)
    info = {}
    if job.kind == "tracker":
        _, changes, writing = VARIANTS[job.name]
        folder = Path(tracks_root) / job.detector / job.name
        s = track_folder(vendored.detections(job.detector), folder,
                         preset(job.detector, **changes), calib_dir=vendored.CALIB,
                         writing=CODE_WRITING if writing == "code" else Writing(),
                         sequences=seqs)
        info = {"frames": s.frames, "rows": s.rows, "track_s": round(s.track_s, 4)}
        if job.name == "robmot-code":      # against the C++ it mirrors, row by row
            t = compare_folders(folder, vendored.reference("authors-cpp", job.detector),
                                sequences=seqs).total
            info["cpp_rows"] = {"reference": t.reference, "ours": t.ours, "missing": t.missing,
                                "extra": t.extra, "conflicts": t.conflicts,
                                "boxes_differ": t.boxes_differ}
    else:
        folder = vendored.reference(job.name, job.detector)
    range_bins = job.name in BY_RANGE
    three_d = job.name in THREE_D
    return {"kind": job.kind, "detector": job.detector, "name": job.name,
            "sequences": list(seqs), "folder": str(folder), "range_bins": range_bins,
            "three_d": three_d,
            "eval_key": _eval_key(folder, seqs, range_bins or three_d) + f" {three_d}", **info,
            "wall_s": round(time.perf_counter() - t0, 3)}


def _eval_key(folder: Path, seqs, by_range: bool) -> str:
    """What `robmot eval` reads of a folder: frame, id, type and 2D box of every row (and,
    for the range bins, the whole row). Variants whose outputs agree there — greedy and
    Hungarian association often do — are scored once."""
    h = hashlib.sha256(f"{by_range} {','.join(seqs)}".encode())
    files = {sequence_name(p): p for p in sequence_files(folder, "tracks")}
    for s in seqs:
        h.update(f"\n#{s}\n".encode())
        if s in files:
            text = read_bytes(files[s])
            if not by_range:
                text = b"\n".join(b" ".join(t[:3] + t[6:10]) for t in
                                  (line.split() for line in text.splitlines()) if t)
            h.update(text)
    return h.hexdigest()


def run_job(job: Job, tracks_root: str) -> dict:
    """One job whole, tracking and scoring (what the pool does in two steps)."""
    r = track_job(job, tracks_root)
    r.update(eval_record(eval_job(r.pop("folder"), r["sequences"], r.pop("range_bins"),
                                  r.pop("three_d"))))
    del r["eval_key"]
    return r


def calibrate_job(detector: str, split: str, min_score) -> dict:
    est, seqs = calibrate_folders(vendored.LABELS, vendored.detections(detector), vendored.CALIB,
                                  gate=GATE_M, types=("Car",), min_score=min_score, split=split)
    return {"detector": detector, "split": split, "min_score": min_score,
            "dt_var_x": est.var_x, "dt_var_y": est.var_y, "pairs": est.pairs,
            "sequences": len(seqs)}


# ----------------------------------------------------------------------------------------
# driver

def jobs() -> list[Job]:
    """Every run, the ones scored per range bin (4x the work) first, so the pool ends even."""
    out = [Job("tracker", d, v) for d in DETECTORS for v in VARIANTS]
    out += [Job("peer", d, p) for p, (_, dets) in PEERS.items() for d in dets]
    return sorted(out, key=lambda j: j.name not in BY_RANGE)


def run(tracks_root: Path, workers: int | None = None, progress=None) -> dict:
    """Run every job and calibration into a new tracks_root (built beside and swapped into
    place, sim.io.outdir); returns the results (also written to tracks_root/results.json):
    rates in percent, the `units` field says so."""
    with staged(Path(tracks_root), REPRODUCE, "--tracks") as tmp:
        res = _run_all(tmp, workers, progress)
        (tmp / "results.json").write_text(json.dumps(res, indent=1) + "\n")
    return res


def read_results(path) -> dict:
    """The results of run() back from its results.json (write_report on them writes the report
    the run wrote); one written before rates were percent (no `units` field) is converted."""
    return read_json(path, records_in_percent)


reproduce = run        # the name `robmot reproduce` and the tests knew it by


def _run_all(tracks_root: Path, workers, progress) -> dict:
    workers = workers or min(2, os.cpu_count() or 1)
    t0 = time.perf_counter()
    todo = jobs()
    cal = [(d, sp, ms) for d in DETECTORS for sp, ms in
           (("train-minus-val", PRESETS[d]["alpha_conf"]), ("training", None),
            ("training", PRESETS[d]["alpha_conf"]))]
    with worker_pool(workers) as pool:
        cfuts = [pool.submit(calibrate_job, *c) for c in cal]
        runs = [f.result() for f in [pool.submit(track_job, j, str(tracks_root)) for j in todo]]
        unique = {}                       # eval_key -> the first run with it
        for r in runs:
            unique.setdefault(r["eval_key"], r)
        efuts = {k: pool.submit(eval_job, r["folder"], r["sequences"], r["range_bins"],
                                r["three_d"]) for k, r in unique.items()}
        for i, r in enumerate(runs, 1):
            r.update(eval_record(efuts[r["eval_key"]].result()))      # rates in percent
            r["scored_as"] = unique[r["eval_key"]]["name"]
            del r["folder"], r["eval_key"], r["range_bins"], r["three_d"]
            if progress:
                progress(i, len(runs), r)
        dts = [f.result() for f in cfuts]
    return {"runs": runs, "dt": dts, "wall_s": round(time.perf_counter() - t0, 1),
            "workers": workers, "scored": len(unique), "units": dict(UNITS)}


# ----------------------------------------------------------------------------------------
# report

def _get(res: dict, kind: str, det: str, name: str) -> dict | None:
    for r in res["runs"]:
        if (r["kind"], r["detector"], r["name"]) == (kind, det, name):
            return r
    return None


def write_report(res: dict, out: Path, command: str) -> Path:
    """out/README.md and out/fig_kitti_val_hota.png from the results of run(), as a
    published report (replaced whole; a folder that is not one is refused)."""
    out = Path(out)
    with staged(out, REPORT, "--out") as tmp:
        fig = _figure(res, tmp / "fig_kitti_val_hota.png")
        md = "\n".join(_sections(res, command, fig.name)) + "\n"
        (tmp / "README.md").write_text(md, encoding="utf-8")
    return out / "README.md"


def _section_3d(res: dict) -> list[str]:
    """AB3DMOT's KITTI 3D MOT evaluation of the headline's trackers (eval_job's "eval3d")."""
    names = (("tracker", "robmot", "robmot"), ("tracker", "robmot-code", "robmot-code"),
             ("peer", "castrack-online", "CasTrack (online)"), ("peer", "ab3dmot", "AB3DMOT"))
    L = ["3D (`robmot eval --similarity 3d`): AB3DMOT's KITTI 3D MOT evaluation, boxes matched "
         "by 3D IoU (docs/kitti.md); sAMOTA and MOTA (at the best score threshold) at 3D IoU "
         "0.25 / 0.5 / 0.7, and HOTA on 3D IoU. The authors' C++ writes no 3D box.", "",
         "| detector | tracker | sAMOTA 0.25 / 0.5 / 0.7 | MOTA 0.25 / 0.5 / 0.7 | HOTA (3D) |",
         "|---|---|---|---|---|"]
    for d in DETECTORS:
        for kind, name, shown in names:
            r = _get(res, kind, d, name)
            e = r.get("eval3d") if r else None
            if e is None:
                continue
            ts = ("0.25", "0.5", "0.7")
            L.append(f"| {DETECTOR_NAMES[d]} | {shown} | "
                     + " / ".join(_pct(e[t]["sAMOTA"]) for t in ts) + " | "
                     + " / ".join(_pct(e[t]["MOTA"]) for t in ts) + f" | {_pct(e['HOTA'])} |")
    return L + [""]


def _tracker(res, det, v):
    return _get(res, "tracker", det, v)


def _sections(res: dict, command: str, fig: str) -> list[str]:
    d_names = [DETECTOR_NAMES[d] for d in DETECTORS]
    L = ["# RobMOT on real KITTI: the paper's validation tables on real detections", "",
         f"Regenerate: `{command}` (about a minute on 2 cores; every number below is "
         "deterministic, so a rerun writes this file again byte for byte).", "",
         "## Conditions", "",
         "- **Data**: the KITTI tracking training labels and calibration, and four real "
         "detectors' outputs on them (`data/kitti/`, see its README), all in this repository. "
         "Scored on the **val** split (0001 0006 0008 0010 0012 0013 0014 0015 0016 0018 0019, "
         "3,908 frames; the paper's \"validation\"). **CasA's detection files lack sequence "
         "0019**, so every CasA row is scored on the other ten (2,849 frames), the C++ and peer "
         "outputs for CasA too.",
         "- **Scoring**: `robmot eval` = TrackEval's Kitti2DBox, class Car, 2D-box IoU, HOTA "
         "averaged over its 19 thresholds, CLEAR and Identity at IoU 0.5.",
         "- **No ego poses**: KITTI's oxts files are not here, so every tracker (ours, the "
         "authors' C++, CasTrack, AB3DMOT) tracks in the sensor frame with identity poses; the "
         "paper's own runs used poses.",
         "- **Thresholds**: the paper's appendix presets as they are (σ, α_legit, α_nconf, "
         "α_conf, D_t); nothing tuned on these numbers. A track's 2D box is the one "
         "`robmot track` writes (see docs/kitti.md).",
         "- The paper's tables are quoted as printed. They come from runs with ego poses, on "
         "the authors' code (retrospective output), and Tables *ref_analysis* and "
         "*w_wo_track_val* give different HOTA for the same detector with everything on "
         "(CasA 82.2 vs 83.61, PointRCNN 76.7 vs 78.0).", "",
         f"![HOTA on KITTI val per detector]({fig})", ""]
    # headline
    L += ["## Headline: HOTA / MOTA / IDSW on KITTI val", "",
          "| detector | robmot (paper formulation, online) | robmot-code (authors' code choices) "
          "| authors' C++ | CasTrack (online) | AB3DMOT | paper (Table ref_analysis, D_t on) |",
          "|---|---|---|---|---|---|---|"]
    for d in DETECTORS:
        cells = [_hmi(_tracker(res, d, "robmot")), _hmi(_tracker(res, d, "robmot-code"))]
        cells += [_hmi(_get(res, "peer", d, p)) for p in PEERS]
        pap = paper.REF_ANALYSIS
        cells.append(f"{pap['HOTA'][d]['Y']} / {pap['MOTA'][d]['Y']} / {pap['IDSW'][d]['Y']}")
        L.append(f"| {DETECTOR_NAMES[d]} | " + " | ".join(cells) + " |")
    L += ["", "Each cell: HOTA / MOTA in %, IDSW.", ""]
    L += _section_3d(res)
    L += ["`robmot-code` against the authors' C++ it mirrors, row by row on these sequences "
          "(rows matched by frame and camera-frame centre, ids one to one; `sim.eval.rows`, "
          "docs/kitti.md):", "",
          "| detector | C++ rows | ours | missing | extra | conflicting ids | other 2D box |",
          "|---|---|---|---|---|---|---|"]
    for d in DETECTORS:
        c = _tracker(res, d, "robmot-code")["cpp_rows"]
        L.append(f"| {DETECTOR_NAMES[d]} | {c['reference']:,} | {c['ours']:,} | {c['missing']} | "
                 f"{c['extra']} | {c['conflicts']} | {c['boxes_differ']} |")
    L.append("")
    # ref_analysis
    L += ["## Table ref_analysis on real detections: with and without D_t", "",
          "| metric | tracker | D_t | " + " | ".join(d_names) + " |",
          "|---|---|---|" + "---|" * len(DETECTORS)]
    for m, pct in (("HOTA", True), ("MOTA", True), ("IDSW", False), ("MT", False)):
        for label, on, off in (("robmot", "robmot", "robmot-no-dt"),
                               ("robmot-code", "robmot-code", "robmot-code-no-dt")):
            ys = [_tracker(res, d, on)["summary"][m] for d in DETECTORS]
            ns = [_tracker(res, d, off)["summary"][m] for d in DETECTORS]
            fmt = _pct if pct else (lambda v: str(int(v)))
            L.append(f"| {m} | {label} | Y | " + " | ".join(fmt(v) for v in ys) + " |")
            L.append(f"| {m} | {label} | N | " + " | ".join(fmt(v) for v in ns) + " |")
            L.append(f"| {m} | {label} | Y − N | " + " | ".join(
                f"**{_delta(y, n, pct)}**" for y, n in zip(ys, ns, strict=False)) + " |")
        pap = paper.REF_ANALYSIS[m]
        L.append(f"| {m} | paper | Y − N | " + " | ".join(
            f"{pap[d]['Y'] - pap[d]['N']:+.1f}" if pct else f"{int(pap[d]['Y'] - pap[d]['N']):+d}"
            for d in DETECTORS) + " |")
    L += [
        "",
        "The paper's Y / N values: "
        + "; ".join(
            f"{DETECTOR_NAMES[d]} HOTA {paper.REF_ANALYSIS['HOTA'][d]['Y']} / "
            f"{paper.REF_ANALYSIS['HOTA'][d]['N']}"
            for d in DETECTORS
        )
        + " (VirConv, not here: "
        f"{paper.REF_ANALYSIS['HOTA']['virconv']['Y']} / "
        f"{paper.REF_ANALYSIS['HOTA']['virconv']['N']}).",
        "",
    ]
    # w_wo_track_val
    L += [
        "## Table w_wo_track_val on real detections: with and without the validity mechanism",
        "",
        "Without it (`robmot-no-validity`): detections with score ≥ the preset's α_nconf, "
        "every track reported from birth, dropped after 12 frames unmatched (the field's usual "
        "baseline, as CasTrack and AB3DMOT do).",
        "",
        "| metric | validity | " + " | ".join(d_names) + " |",
        "|---|---|" + "---|" * len(DETECTORS),
    ]
    for m, pct in (("HOTA", True), ("MOTA", True), ("IDSW", False)):
        fmt = _pct if pct else (lambda v: str(int(v)))
        for on, off in (("robmot", "robmot-no-validity"),
                        ("robmot-code", "robmot-code-no-validity")):
            ys = [_tracker(res, d, on)["summary"][m] for d in DETECTORS]
            ns = [_tracker(res, d, off)["summary"][m] for d in DETECTORS]
            L.append(f"| {m} | Y (`{on}`) | " + " | ".join(fmt(v) for v in ys) + " |")
            L.append(f"| {m} | N (`{off}`) | " + " | ".join(fmt(v) for v in ns) + " |")
            L.append(
                f"| {m} | Y − N | "
                + " | ".join(f"**{_delta(y, n, pct)}**" for y, n in zip(ys, ns, strict=False))
                + " |"
            )
        pap = paper.W_WO_TRACK_VAL[m]
        L.append(f"| {m} | paper Y / N | " + " | ".join(
            f"{pap[d]['Y']} / {pap[d]['N']}" for d in DETECTORS) + " |")
    L.append("")
    # code choices
    L += [
        "## What each of the authors' code choices is worth",
        "",
        "HOTA of each variant, and its difference to `robmot` (the paper's formulation).",
        "",
        "| variant | what | " + " | ".join(d_names) + " |",
        "|---|---|" + "---|" * len(DETECTORS),
    ]
    for v, (what, _, _) in VARIANTS.items():
        cells = []
        for d in DETECTORS:
            h = _tracker(res, d, v)["summary"]["HOTA"]
            base = _tracker(res, d, "robmot")["summary"]["HOTA"]
            cells.append(f"{_pct(h)}" + ("" if v == "robmot" else f" ({_delta(h, base)})"))
        L.append(f"| `{v}` | {what} | " + " | ".join(cells) + " |")
    L.append("")
    # full table
    L += [
        "## Every run",
        "",
        "| detector | tracker | HOTA | DetA | AssA | MOTA | IDSW | MT | FP | FN | "
        "latency [frames] | never reported |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for d in DETECTORS:
        rows = [(v, _tracker(res, d, v)) for v in VARIANTS]
        rows += [(PEERS[p][0], _get(res, "peer", d, p)) for p in PEERS]
        for name, r in rows:
            if r is None:
                continue
            s, m = r["summary"], r["measures"]
            lat = m["confirm_latency_frames"]
            L.append(f"| {DETECTOR_NAMES[d]} | {name} | {_pct(s['HOTA'])} | {_pct(s['DetA'])} | "
                     f"{_pct(s['AssA'])} | {_pct(s['MOTA'])} | {s['IDSW']} | {s['MT']} | "
                     f"{s['FP']} | {s['FN']} | {'–' if lat is None else f'{lat:.1f}'} | "
                     f"{m['label_tracks_never_reported']} of {m['label_tracks']} |")
    L += ["", "Latency: frames from a label track's first evaluated frame to the first frame a "
          "reported box matches it (IoU ≥ 0.5); retrospective output reports a confirmed track's "
          "earlier frames too, so its latency is near 0.", ""]
    # by range
    L += ["## MOTA by range (BEV distance to the LiDAR, the paper's Waymo bins)", "",
          "| detector | tracker | MOTA 0–30 m | 30–50 m | 50+ m | HOTA 0–30 m | 30–50 m | 50+ m |",
          "|---|---|---|---|---|---|---|---|"]
    for d in DETECTORS:
        for name, r in [(v, _tracker(res, d, v)) for v in VARIANTS] + \
                       [(PEERS[p][0], _get(res, "peer", d, p)) for p in PEERS]:
            if r is None or r["by_range"]["0-30"]["MOTA"] is None:
                continue
            b = r["by_range"]
            L.append(f"| {DETECTOR_NAMES[d]} | {name} | " + " | ".join(
                _pct(b[k]["MOTA"]) for k in ("0-30", "30-50", "50-inf")) + " | " + " | ".join(
                _pct(b[k]["HOTA"]) for k in ("0-30", "30-50", "50-inf")) + " |")
    L.append("")
    # D_t
    L += [
        "## D_t from the labels against the appendix",
        "",
        f"`robmot calibrate` (the paper's equation: population variance of truth − detection "
        f"over matched pairs, per LiDAR axis; Hungarian matching on BEV centre distance, gate "
        f"{GATE_M:g} m, Car): on train-minus-val (the split the val scores above do not see) "
        'and on all 21 training sequences (as the paper\'s "training"), with every detection or '
        "only those the gate keeps (score ≥ α_conf).",
        "",
        "| detector | appendix σx² / σy² [m²] | train-minus-val, score ≥ α_conf "
        "| training, all | training, score ≥ α_conf |",
        "|---|---|---|---|---|",
    ]
    for d in DETECTORS:
        ax, ay = paper.APPENDIX_DT[d]
        cells = []
        for sp, filt in (("train-minus-val", True), ("training", False), ("training", True)):
            e = next(x for x in res["dt"] if x["detector"] == d and x["split"] == sp
                     and (x["min_score"] is not None) == filt)
            cells.append(f"{e['dt_var_x']:.4f} / {e['dt_var_y']:.4f} ({e['pairs']:,})")
        L.append(f"| {DETECTOR_NAMES[d]} | {ax:.4f} / {ay:.4f} | " + " | ".join(cells) + " |")
    L += ["", "In parentheses: matched pairs.", ""]
    L += ["## What it found", ""] + _findings(res) + [""]
    return L


def _hmi(r) -> str:
    if r is None:
        return "–"
    s = r["summary"]
    return f"{_pct(s['HOTA'])} / {_pct(s['MOTA'])} / {s['IDSW']}"


def _span(vals, pct=True) -> str:
    vals = [round(v, 2) + 0.0 if pct else v for v in vals]     # + 0.0: no "-0.00"
    lo, hi = min(vals), max(vals)
    f = (lambda x: f"{x:+.2f}") if pct else (lambda x: f"{int(x):+d}")
    return f(lo) if abs(hi - lo) < 1e-9 else f"{f(lo)} to {f(hi)}"


def _count(vals, sign) -> int:
    return sum(1 for v in vals if sign * v > 0)


def _findings(res: dict) -> list[str]:
    """Sentences worded from the numbers: which way each effect goes, how large, where the
    paper stands; never a claim the numbers do not carry."""
    H = lambda d, v: _tracker(res, d, v)["summary"]["HOTA"]  # noqa: E731
    S = lambda d, v, m: _tracker(res, d, v)["summary"][m]  # noqa: E731
    n = len(DETECTORS)
    out = []
    for base, on, off in (("robmot", "robmot", "robmot-no-dt"),
                          ("robmot-code", "robmot-code", "robmot-code-no-dt")):
        dh = [H(d, on) - H(d, off) for d in DETECTORS]
        dm = [S(d, on, "MOTA") - S(d, off, "MOTA") for d in DETECTORS]
        di = [S(d, on, "IDSW") - S(d, off, "IDSW") for d in DETECTORS]
        out.append(f"- **D_t ({base})**: HOTA rises with D_t on {_count(dh, 1)} of {n} detectors "
                   f"({_span(dh)} points), MOTA on {_count(dm, 1)} ({_span(dm)}), IDSW falls on "
                   f"{_count(di, -1)} ({_span(di, False)}).")
    pap = [
        paper.REF_ANALYSIS["HOTA"][d]["Y"] - paper.REF_ANALYSIS["HOTA"][d]["N"] for d in DETECTORS
    ]
    out.append(f"  The paper reports +{min(pap):.1f} to +{max(pap):.1f} HOTA on these four "
               "detectors, with ego poses.")
    for on, off in (("robmot", "robmot-no-validity"), ("robmot-code", "robmot-code-no-validity")):
        dh = [H(d, on) - H(d, off) for d in DETECTORS]
        dm = [S(d, on, "MOTA") - S(d, off, "MOTA") for d in DETECTORS]
        lower = [DETECTOR_NAMES[d] for d, x in zip(DETECTORS, dh, strict=False) if x < 0]
        out.append(f"- **Validity ({on})**: against the score-threshold + max-age baseline, the "
                   f"validity mechanism changes HOTA by {_span(dh)} points (higher on "
                   f"{_count(dh, 1)} of {n}" + (f"; lower on {', '.join(lower)}" if lower else "")
                   + f") and MOTA by {_span(dm)} (higher on {_count(dm, 1)}).")
    pap = [paper.W_WO_TRACK_VAL["HOTA"][d]["Y"] - paper.W_WO_TRACK_VAL["HOTA"][d]["N"]
           for d in DETECTORS]
    out.append(f"  The paper reports +{min(pap):.2f} to +{max(pap):.2f} HOTA on these four.")
    dh = [H(d, "robmot-code") - H(d, "robmot") for d in DETECTORS]
    out.append(f"- **Online vs the code's output**: `robmot-code` scores {_span(dh)} HOTA above "
               "`robmot`. " + "; ".join(
                   f"`{v}` alone {_span([H(d, v) - H(d, 'robmot') for d in DETECTORS])}"
                   for v in ("output=retrospective", "validity_score=code", "association=greedy",
                             "report_box=detection", "bounds=code", "writing=code")) + ".")
    cpp = [(_get(res, "peer", d, "authors-cpp"), d) for d in DETECTORS]
    diffs = [H(d, "robmot-code") - r["summary"]["HOTA"] for r, d in cpp if r]
    rows = [_tracker(res, d, "robmot-code")["cpp_rows"] for d in DETECTORS]
    same = [r["missing"] == r["extra"] == r["conflicts"] == 0 for r in rows]
    out.append(f"- **Against the authors' C++** on the same files: `robmot-code` writes the "
               f"C++'s rows exactly on {sum(same)} of {n} detectors "
               f"({sum(r['reference'] for r in rows):,} rows; "
               f"{sum(r['missing'] + r['extra'] + r['conflicts'] for r in rows)} missing, extra "
               f"or with another id); HOTA differs by {_span(diffs)}.")
    ct = [(H(d, "robmot") - _get(res, "peer", d, "castrack-online")["summary"]["HOTA"])
          for d in DETECTORS]
    ctc = [(H(d, "robmot-code") - _get(res, "peer", d, "castrack-online")["summary"]["HOTA"])
           for d in DETECTORS]
    out.append(f"- **Against CasTrack (online)**, both without poses: `robmot` {_span(ct)} HOTA, "
               f"`robmot-code` {_span(ctc)}.")
    return out


def _figure(res: dict, path: Path) -> Path:
    import matplotlib  # here, not at the top: matplotlib is slow to import (start-up)

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # optional: matplotlib (the testbed extra)

    series = [("robmot", lambda d: _tracker(res, d, "robmot")),
              ("robmot-no-dt", lambda d: _tracker(res, d, "robmot-no-dt")),
              ("robmot-no-validity", lambda d: _tracker(res, d, "robmot-no-validity")),
              ("robmot-code", lambda d: _tracker(res, d, "robmot-code")),
              ("authors' C++", lambda d: _get(res, "peer", d, "authors-cpp")),
              ("CasTrack (online)", lambda d: _get(res, "peer", d, "castrack-online")),
              ("AB3DMOT", lambda d: _get(res, "peer", d, "ab3dmot"))]
    x = np.arange(len(DETECTORS))
    w = 0.8 / (len(series) + 1)
    fig, ax = plt.subplots(figsize=(9, 4.2), dpi=100)
    for i, (label, get) in enumerate(series):
        vals = [r["summary"]["HOTA"] if (r := get(d)) else np.nan for d in DETECTORS]
        ax.bar(x + (i - len(series) / 2) * w, vals, w, label=label)
    pap = [paper.REF_ANALYSIS["HOTA"][d]["Y"] for d in DETECTORS]
    ax.bar(x + (len(series) / 2) * w, pap, w, label="paper (ref_analysis, D_t on)",
           color="none", edgecolor="black", hatch="//")
    ax.set_xticks(x, [DETECTOR_NAMES[d] for d in DETECTORS])
    ax.set_ylabel("HOTA on KITTI val [%]")
    ax.set_ylim(50, 90)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=7, ncol=4, loc="upper center", bbox_to_anchor=(0.5, -0.08))
    ax.set_title("Real detections, no ego poses, TrackEval Kitti2DBox (Car); CasA without 0019",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
