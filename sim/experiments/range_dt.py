"""Range-adaptive D_t judged on real KITTI: the paper's future work, fitted and scored.

For each of the four detectors: D_t fitted on train-minus-val (the split the scores below never
see) with `robmot calibrate`'s matching — once as the paper's constant, once by range
(σ²(r) = a + b·r² per LiDAR axis, `robmot calibrate --by-range`) — both from the detections the
tracker's gate keeps (score ≥ α_conf). Then KITTI val is tracked with `robmot` and `robmot-code`
under three D_t: the appendix constant, the constant refit, and the range model (`dt_model:
range`), and scored by `robmot eval` overall and per range bin (0–30, 30–50, 50+ m by label
distance), with the id kept after label gaps. The refit constant separates what the range
dependence is worth from what a refit alone is worth.
"""
from __future__ import annotations

import json
import os
import time
from pathlib import Path

import numpy as np

from robmot.config import PRESETS, preset
from robmot.config import VARIANTS as CONFIG_VARIANTS
from sim.base.detectors import DETECTOR_NAMES, DETECTORS
from sim.base.paths import REPO_ROOT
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
from sim.io.outdir import REPORT, REPRODUCE, staged
from sim.kitti import paper
from sim.kitti.track import CODE_WRITING, Writing, track_folder
from sim.metrics.units import UNITS, is_rate, read_json, to_percent
from sim.report.occlusion import hidden_frames
from sim.report.stats import mean_ci
from sim.study.driver import run_study
from sim.study.spec import load_study
from sim.study.table import current_units

_CODE = dict(CONFIG_VARIANTS["robmot-code"])

# name -> (TrackerConfig changes, how `robmot track` writes). With the detector's own 2D boxes
# (robmot's default) the 2D-box evaluation sees D_t only through association and track life;
# `robmot-projected` writes the filtered 3D box projected through P2, so the filtered position
# itself is scored too.
TRACKERS = {"robmot": ({}, None), "robmot-projected": ({}, "projected"),
            "robmot-code": (_CODE, "code")}
DT_MODELS = ("appendix", "constant-fit", "range-fit")
BINS = ("0-30", "30-50", "50-inf")
FIT_SPLIT = "train-minus-val"


def fit_job(detector: str) -> dict:
    """The constant and the range D_t of one detector, fitted on train-minus-val."""
    kw = dict(gate=GATE_M, types=("Car",), min_score=PRESETS[detector]["alpha_conf"],
              split=FIT_SPLIT)
    const, _ = calibrate_folders(vendored.LABELS, vendored.detections(detector), vendored.CALIB,
                                 **kw)
    rng, _ = calibrate_folders(vendored.LABELS, vendored.detections(detector), vendored.CALIB,
                               by_range=True, **kw)
    return {"detector": detector, "pairs": const.pairs,
            "constant": {"dt_var_x": const.var_x, "dt_var_y": const.var_y},
            "range": {"dt_model": "range", "dt_var_x": rng.a_x, "dt_var_x_r2": rng.b_x,
                      "dt_var_y": rng.a_y, "dt_var_y_r2": rng.b_y},
            "bins": {"edges": list(rng.edges), "pairs": list(rng.pairs),
                     "var_x": list(rng.var_x), "var_y": list(rng.var_y)}}


def dt_changes(fit: dict, model: str) -> dict:
    if model == "appendix":
        return {}
    return dict(fit["constant"] if model == "constant-fit" else fit["range"])


def track_and_score(detector: str, tracker: str, model: str, fit: dict, root: str) -> dict:
    t0 = time.perf_counter()
    changes, writing = TRACKERS[tracker]
    seqs = val_sequences(detector)
    folder = Path(root) / detector / f"{tracker}.{model}"
    how = {"code": CODE_WRITING, "projected": Writing(box2d="projected"), None: Writing()}
    track_folder(vendored.detections(detector), folder,
                 preset(detector, **changes, **dt_changes(fit, model)), calib_dir=vendored.CALIB,
                 writing=how[writing], sequences=seqs)
    rec = eval_record(eval_job(str(folder), list(seqs), True))      # rates in percent
    return {"detector": detector, "tracker": tracker, "model": model, **rec,
            "wall_s": round(time.perf_counter() - t0, 2)}


def run(root: Path, workers: int | None = None, progress=None) -> dict:
    """Fit, track and score everything into a new `root` (a marked folder); the results (also
    root/results.json: rates in percent, the `units` field says so)."""
    workers = workers or min(2, os.cpu_count() or 1)
    t0 = time.perf_counter()
    with staged(Path(root), REPRODUCE, "--tracks") as tmp:
        with worker_pool(workers) as pool:
            fits = {f["detector"]: f for f in pool.map(fit_job, DETECTORS)}
            futs = [pool.submit(track_and_score, d, t, m, fits[d], str(tmp))
                    for d in DETECTORS for t in TRACKERS for m in DT_MODELS]
            runs = []
            for i, f in enumerate(futs, 1):
                runs.append(f.result())
                if progress:
                    progress(i, len(futs), runs[-1])
        sim = simulate(tmp / "sim", workers)
        res = {"fits": fits, "runs": runs, "sim": sim,
               "wall_s": round(time.perf_counter() - t0, 1), "workers": workers,
               "units": dict(UNITS)}
        (tmp / "results.json").write_text(json.dumps(res, indent=1) + "\n")
    return res


def read_results(path) -> dict:
    """The results of run() back from its results.json (write_report on them writes the report
    the run wrote); one written before rates were percent (no `units` field: the runs' scores
    and the simulation's re-identification rates as fractions) is converted."""
    return read_json(path, _in_percent)


def _in_percent(data: dict) -> dict:
    sim = [{**r, **{m: {**r[m], **{k: to_percent(r[m][k]) for k in ("mean", "half")}}
                    for m in SIM_METRICS if is_rate(m)}} for r in data.get("sim") or []]
    return {**records_in_percent(data), "sim": sim}


SIM_STUDY = "range_dt_occlusion"      # scenarios/studies/range_dt_occlusion.yaml
SIM_METRICS = ("reid_rate", "drift_mean_m", "drift_at_reappearance_m")


def simulate(out: Path, workers: int) -> list[dict]:
    """The simulation half: the study (a parked car at 20/40/60 m hidden for ~14-54 frames,
    seen through the labelled CasA profile, RobMOT with the constant or the range D_t, the
    oracle); mean ± 95 % interval over seeds per distance, occlusion and tracker."""
    import pyarrow.parquet as pq  # here: an optional dependency (the study extra)

    study = load_study(REPO_ROOT / "scenarios" / "studies" / f"{SIM_STUDY}.yaml")
    run_study(study, out, workers=workers, progress=False)
    table = current_units(pq.read_table(out / "results.parquet", use_threads=False))
    rows = table.to_pylist()                 # rates in percent (reid_rate), as the table's
    cells: dict[tuple, list[dict]] = {}
    for r in rows:
        key = (r["source.actors.0.start"], r["source.actors.1.start"],
               r["source.actors.1.stops.0.wait"], r["tracker"], r["tracker.set.dt_model"])
        cells.setdefault(key, []).append(r)
    out_rows, hidden = [], {}
    for (car, van, wait, tracker, model), rs in sorted(cells.items()):
        if tracker == "oracle" and model == "range":
            continue                   # the oracle is told the true noise: one row is enough
        car_xy = json.loads(car)
        if (car, wait) not in hidden:
            ov = {"source.actors.0.start": car_xy, "source.actors.1.start": json.loads(van),
                  "source.actors.1.stops.0.wait": wait}
            hidden[(car, wait)] = hidden_frames("occlusion_range", ov, 0).get(1, 0)
        rec = {"range_m": float(car_xy[0]), "wait_s": wait, "hidden_frames": hidden[(car, wait)],
               "tracker": tracker if tracker == "oracle" else f"robmot ({model} D_t)"}
        for m in SIM_METRICS:
            ci = mean_ci(r[m] for r in rs)
            rec[m] = {"mean": ci.mean, "half": ci.half, "n": ci.n}
        out_rows.append(rec)
    return out_rows


# ----------------------------------------------------------------------------------------
# report

def _run(res, d, t, m):
    return next(r for r in res["runs"] if (r["detector"], r["tracker"], r["model"]) == (d, t, m))


def write_report(res: dict, out: Path, command: str) -> Path:
    out = Path(out)
    with staged(out, REPORT, "--out") as tmp:
        figs = [_fig_variance(res, tmp / "fig_dt_by_range.png"),
                _fig_bins(res, tmp / "fig_hota_by_range.png")]
        (tmp / "README.md").write_text("\n".join(_sections(res, command, figs)) + "\n",
                                       encoding="utf-8")
    return out / "README.md"


def _sections(res: dict, command: str, figs) -> list[str]:
    names = [DETECTOR_NAMES[d] for d in DETECTORS]
    L = [
        "# Range-adaptive D_t on real KITTI",
        "",
        f"Regenerate: `{command}` (about three minutes on 2 cores; deterministic, so a rerun "
        "writes this file again byte for byte).",
        "",
        "The paper models the detector's localisation noise D_t as one constant per detector and "
        "names its dependence on range as a limitation. Here D_t is fitted to the KITTI labels by "
        "range and the tracker uses it (`dt_model: range`, docs/tracker.md). **Fit on "
        "train-minus-val, scored on val** (CasA without 0019, which its files lack), no ego poses "
        "(every tracker runs in the sensor frame), the paper's appendix thresholds otherwise.",
        "",
        "**What the KITTI evaluation can see of D_t.** It scores 2D image boxes. `robmot` "
        "writes the matched detection's own 2D box, and `robmot-code` the detection box "
        "projected (as the C++ does), so for both D_t acts only through association (which "
        "detection a track takes) and through a track's life in the cache — not through the "
        "filtered position. `robmot-projected` is `robmot` writing its filtered 3D box "
        "projected through P2: there the filtered position is scored too.",
        "",
        "## D_t by range on train-minus-val",
        "",
        f"`robmot calibrate --by-range` over the detections the gate keeps (score ≥ α_conf), "
        f"Hungarian matching on BEV centre distance, gate {GATE_M:g} m, Car. Variance along the "
        "LiDAR's x (forward) / y (lateral) axes [m²], per range bin of the label box; last "
        "rows: the fitted model σ²(r) = a + b·r² and the appendix constant.",
        "",
        f"![D_t by range]({figs[0].name})",
        "",
        "| range [m] | " + " | ".join(names) + " |",
        "|---|" + "---|" * len(DETECTORS),
    ]
    f0 = res["fits"][DETECTORS[0]]["bins"]
    edges = f0["edges"]
    for i, lo in enumerate(edges):
        label = f"{lo:g}–{edges[i + 1]:g}" if i + 1 < len(edges) else f"{lo:g}+"
        cells = []
        for d in DETECTORS:
            b = res["fits"][d]["bins"]
            vx, vy = b["var_x"][i], b["var_y"][i]
            cells.append("–" if vx is None else f"{vx:.4f} / {vy:.4f} ({b['pairs'][i]:,})")
        L.append(f"| {label} | " + " | ".join(cells) + " |")
    L.append("| fit: a [m²] | " + " | ".join(
        f"{res['fits'][d]['range']['dt_var_x']:.4f} / {res['fits'][d]['range']['dt_var_y']:.4f}"
        for d in DETECTORS) + " |")
    L.append("| fit: b [m²/m²] | " + " | ".join(
        f"{res['fits'][d]['range']['dt_var_x_r2']:.2e} / "
        f"{res['fits'][d]['range']['dt_var_y_r2']:.2e}" for d in DETECTORS) + " |")
    L.append(
        "| constant refit | "
        + " | ".join(
            f"{res['fits'][d]['constant']['dt_var_x']:.4f} / "
            f"{res['fits'][d]['constant']['dt_var_y']:.4f}"
            for d in DETECTORS
        )
        + " |"
    )
    L.append(
        "| appendix constant | "
        + " | ".join(
            f"{paper.APPENDIX_DT[d][0]:.4f} / {paper.APPENDIX_DT[d][1]:.4f}" for d in DETECTORS
        )
        + " |"
    )
    L += ["", "In parentheses: matched pairs.", ""]
    # overall
    L += ["## KITTI val: constant vs range D_t", "",
          "HOTA / MOTA in %, IDSW; `appendix` = the paper's constant, `constant-fit` = the "
          "constant refit on train-minus-val, `range-fit` = σ²(r) = a + b·r² fitted on "
          "train-minus-val.", "",
          "| tracker | D_t | " + " | ".join(names) + " |", "|---|---|" + "---|" * len(DETECTORS)]
    for t in TRACKERS:
        for m in DT_MODELS:
            cells = []
            for d in DETECTORS:
                s = _run(res, d, t, m)["summary"]
                cells.append(f"{_pct(s['HOTA'])} / {_pct(s['MOTA'])} / {s['IDSW']}")
            L.append(f"| `{t}` | {m} | " + " | ".join(cells) + " |")
    L.append("")
    # bins
    L += ["## Per range bin (label distance)", "",
          f"![HOTA per range bin]({figs[1].name})", "",
          "HOTA / MOTA in %, IDSW per bin; Δ = range-fit − constant-fit (the worth of the range "
          "dependence with the same data), and range-fit − appendix.", ""]
    for t in TRACKERS:
        L += [f"### `{t}`", "", "| detector | D_t | " + " | ".join(f"{b} m" for b in BINS) + " |",
              "|---|---|" + "---|" * len(BINS)]
        for d in DETECTORS:
            for m in DT_MODELS:
                b = _run(res, d, t, m)["by_range"]
                L.append(f"| {DETECTOR_NAMES[d]} | {m} | " + " | ".join(
                    f"{_pct(b[k]['HOTA'])} / {_pct(b[k]['MOTA'])} / {b[k]['IDSW']}"
                    for k in BINS) + " |")
            rb, cb, ab = (_run(res, d, t, m)["by_range"] for m in ("range-fit", "constant-fit",
                                                                   "appendix"))
            L.append(
                f"| {DETECTOR_NAMES[d]} | Δ vs constant-fit | "
                + " | ".join(
                    f"**{_delta(rb[k]['HOTA'], cb[k]['HOTA'])}** / "
                    f"{_delta(rb[k]['MOTA'], cb[k]['MOTA'])}"
                    f" / {_delta(rb[k]['IDSW'], cb[k]['IDSW'], False)}"
                    for k in BINS
                )
                + " |"
            )
            L.append(f"| {DETECTOR_NAMES[d]} | Δ vs appendix | " + " | ".join(
                f"{_delta(rb[k]['HOTA'], ab[k]['HOTA'])} / {_delta(rb[k]['MOTA'], ab[k]['MOTA'])}"
                f" / {_delta(rb[k]['IDSW'], ab[k]['IDSW'], False)}" for k in BINS) + " |")
        L.append("")
    # id after gaps
    L += ["## Id kept after a label gap of ≥ 10 frames", "",
          "| tracker | D_t | " + " | ".join(names) + " |", "|---|---|" + "---|" * len(DETECTORS)]
    for t in TRACKERS:
        for m in DT_MODELS:
            cells = []
            for d in DETECTORS:
                ms = _run(res, d, t, m)["measures"]
                k = ms["id_kept_after_gap"]
                cells.append(f"{'–' if k is None else f'{k:.0f}%'} of "      # percent
                             f"{ms['gap_episodes_matched']}")
            L.append(f"| `{t}` | {m} | " + " | ".join(cells) + " |")
    L += ["", "KITTI val has very few such gaps (label tracks that leave the evaluation for ten "
          "frames or more and come back), so this row says little either way.", ""]
    L += _sim_section(res)
    L += ["## What it found", ""] + _findings(res) + [
          "  A reading of the real-data result, not a measurement: without ego poses every "
          "object moves in the sensor frame with the ego's own motion, so a far object's track "
          "also follows that motion; a larger D_t there makes the filter lean on its "
          "constant-acceleration prediction, which lags. With real poses (not available here) "
          "parked or slow far objects would move little in the world frame, where the paper "
          "places its drift argument — the simulation above is that case."] + _sim_findings(res) \
        + [""]
    return L


def _findings(res: dict) -> list[str]:
    out = []
    for t in TRACKERS:
        near, far, overall = [], [], []
        for d in DETECTORS:
            r, c = _run(res, d, t, "range-fit"), _run(res, d, t, "constant-fit")
            near.append(r["by_range"]["0-30"]["HOTA"] - c["by_range"]["0-30"]["HOTA"])
            far.append(np.mean([r["by_range"][b]["HOTA"] - c["by_range"][b]["HOTA"]
                                for b in ("30-50", "50-inf")]))
            overall.append(r["summary"]["HOTA"] - c["summary"]["HOTA"])
        better_far = sum(x > 0 for x in far)
        no_loss_near = sum(x >= -0.05 for x in near)
        goal = better_far == len(DETECTORS) and no_loss_near == len(DETECTORS)
        out.append(
            f"- **`{t}`, range vs constant D_t fitted on the same data**: beyond 30 m "
            "(mean of the "
            f"30–50 and 50+ bins) HOTA {_rng(far)} points, higher on {better_far} of "
            f"{len(DETECTORS)} detectors; within 30 m {_rng(near)}, no loss on {no_loss_near} of "
            f"{len(DETECTORS)}; overall {_rng(overall)}. The goal (better beyond 30 m on every "
            f"detector without a loss within 30 m) is {'met' if goal else 'not met'}."
        )
        ap = [_run(res, d, t, "range-fit")["summary"]["HOTA"]
              - _run(res, d, t, "appendix")["summary"]["HOTA"] for d in DETECTORS]
        cf = [_run(res, d, t, "constant-fit")["summary"]["HOTA"]
              - _run(res, d, t, "appendix")["summary"]["HOTA"] for d in DETECTORS]
        out.append(f"  Against the appendix constant: range-fit {_rng(ap)} HOTA overall; the "
                   f"constant refit alone {_rng(cf)}.")
    return out


def _sim_section(res: dict) -> list[str]:
    if not res.get("sim"):
        return []
    L = ["## Simulation: a distant occluded car", "",
         f"`scenarios/studies/{SIM_STUDY}.yaml`: a car parked 20, 40 or 60 m ahead of a waiting "
         "ego is hidden by a van that stops in front of it (hidden frames measured from the "
         "sensor's evaluable mask), seen through the labelled CasA profile (fitted on "
         "train-minus-val; its localisation noise grows with range as the real one does), "
         "tracked by RobMOT with the CasA D_t of the first table — the constant refit or the "
         "range model — and by the oracle (true association, told the true noise). Mean ± 95 % "
         "interval over 8 seeds. Re-identification: the car is reported under its old id after "
         "the occlusion; drift: the coasting prediction's BEV error while hidden [m]; at "
         "reappearance: the prior's error when it is seen again [m].", "",
         "| range | hidden frames | tracker | re-identified | drift [m] | at reappearance [m] |",
         "|---|---|---|---|---|---|"]
    for r in res["sim"]:
        cells = []
        for m in SIM_METRICS:
            v = r[m]
            if v["mean"] is None:
                cells.append("–")
            elif m == "reid_rate":            # percent
                cells.append(f"{v['mean']:.0f}%" + (f" ± {v['half']:.0f}%" if v["half"] else ""))
            else:
                cells.append(f"{v['mean']:.2f}" + (f" ± {v['half']:.2f}" if v["half"] else ""))
        L.append(f"| {r['range_m']:.0f} m | {r['hidden_frames']} | {r['tracker']} | "
                 + " | ".join(cells) + " |")
    return L + [""]


def _sim_findings(res: dict) -> list[str]:
    if not res.get("sim"):
        return []
    by = {(r["range_m"], r["wait_s"], r["tracker"]): r for r in res["sim"]}
    lines = []
    for rng in sorted({r["range_m"] for r in res["sim"]}):
        d, reid = [], []
        for (rr, w, t), r in by.items():
            if rr != rng or t != "robmot (range D_t)":
                continue
            c = by[(rr, w, "robmot (constant D_t)")]
            if r["drift_mean_m"]["mean"] is not None and c["drift_mean_m"]["mean"] is not None:
                d.append(r["drift_mean_m"]["mean"] - c["drift_mean_m"]["mean"])
            if r["reid_rate"]["mean"] is not None and c["reid_rate"]["mean"] is not None:
                reid.append(r["reid_rate"]["mean"] - c["reid_rate"]["mean"])
        if d:
            lines.append(f"  at {rng:.0f} m: drift {min(d):+.2f} to {max(d):+.2f} m, "
                         f"re-identification {min(reid):+.0f}% to {max(reid):+.0f}%")
    return (["- **Simulation, a parked car hidden at 20, 40, 60 m** (range vs constant D_t, both "
             "fitted; differences of the seed means over the three occlusion lengths; the "
             "intervals of the table above are wide, 8 seeds): the range model changes the "
             "coasting drift by a few centimetres either way — it neither mitigates nor worsens "
             "drift of a distant hidden car measurably:"] + lines) if lines else []


def _rng(vals) -> str:
    v = [round(x, 2) + 0.0 for x in vals]          # points (percent)
    lo, hi = min(v), max(v)
    return f"{lo:+.2f}" if lo == hi else f"{lo:+.2f} to {hi:+.2f}"


def _fig_variance(res: dict, path: Path) -> Path:
    import matplotlib  # here, not at the top: matplotlib is slow to import (start-up)

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # optional: matplotlib (the testbed extra)

    fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), dpi=100, sharey=True)
    r = np.linspace(0, 80, 161)
    for k, (ax, axis) in enumerate(zip(axes, ("x (forward)", "y (lateral)"), strict=False)):
        for i, d in enumerate(DETECTORS):
            f = res["fits"][d]
            b = f["bins"]
            edges = b["edges"]
            mids = [(edges[j] + edges[j + 1]) / 2 if j + 1 < len(edges) else edges[j] + 10
                    for j in range(len(edges))]
            vals = b["var_x"] if k == 0 else b["var_y"]
            pts = [(m, v) for m, v in zip(mids, vals, strict=False) if v is not None]
            color = f"C{i}"
            ax.plot(*zip(*pts, strict=False), "o", color=color, ms=4)
            a, bb = ((f["range"]["dt_var_x"], f["range"]["dt_var_x_r2"]) if k == 0 else
                     (f["range"]["dt_var_y"], f["range"]["dt_var_y_r2"]))
            ax.plot(r, a + bb * r ** 2, "-", color=color, label=DETECTOR_NAMES[d])
            ax.axhline(paper.APPENDIX_DT[d][k], color=color, ls=":", lw=1)
        ax.set_xlabel("range of the label box [m]")
        ax.set_title(f"σ² along LiDAR {axis}", fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("variance [m²]")
    axes[0].legend(fontsize=7)
    fig.suptitle("D_t by range (dots: bins, lines: a + b·r² fit, dotted: appendix constant)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path


def _fig_bins(res: dict, path: Path) -> Path:
    import matplotlib  # here, not at the top: matplotlib is slow to import (start-up)

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # optional: matplotlib (the testbed extra)

    fig, axes = plt.subplots(1, len(TRACKERS), figsize=(9, 3.6), dpi=100, sharey=True)
    x = np.arange(len(BINS))
    for ax, t in zip(axes, TRACKERS, strict=False):
        for i, d in enumerate(DETECTORS):
            for m, ls in (("constant-fit", ":"), ("range-fit", "-")):
                b = _run(res, d, t, m)["by_range"]
                ax.plot(x, [b[k]["HOTA"] for k in BINS], ls, marker="o", ms=3,
                        color=f"C{i}", label=f"{DETECTOR_NAMES[d]} {m}")
        ax.set_xticks(x, [f"{b} m" for b in BINS])
        ax.set_title(t, fontsize=9)
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("HOTA on KITTI val [%]")
    axes[0].legend(fontsize=6, ncol=2)
    fig.suptitle("HOTA per range bin: constant D_t (dotted) vs range D_t (solid), both fitted "
                 "on train-minus-val", fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
