"""reports/online_tuning: an online RobMOT tuned per detector, against the paper and the code.

For each of the four detectors with files here (CasA, PointRCNN, PV-RCNN, SECOND):

1. tune: ``robmot tune`` on **train-minus-val** (the ten training sequences outside val) with
   the detector's appendix preset as the start, ``output=online`` fixed, every threshold the
   paper's validity mechanism uses searched (α_legit, α_nconf, α_conf, σ, σ_est_certainty,
   score_floor), 200 trials, seed 0, 2 workers. The searches are stored beside the preset files
   (``OUT/<det>-online.optuna.journal``), so a rerun resumes or, when done, skips them.
   The same start tuned in simulation (parked_drift + dense_traffic × 3 seeds with the
   detector's noise profile, 60 trials): thresholds for a detector without labels.
2. score on **val** (never seen while tuning): the tuned online configuration, ``robmot``
   (the paper's presets, online), ``robmot-code`` (the authors' code choices, retrospective
   output), to locate the floor the tuned thresholds with retrospective output, and the
   simulation-tuned thresholds; the same on train-minus-val for comparison.
3. write the report: REPORT/README.md, its figures, and the tuned preset files in
   REPORT/presets/ (what robmot.config.PRESETS["<det>-online"] holds).

    results = run(WORK)                              # steps 1 and 2, WORK/results.json
    write_report(results, WORK, REPORT, command)     # step 3
    online_tuning(WORK, REPORT, ...)                 # the three (`robmot tune-online`)

Every number of the report comes from WORK/results.json (the val and train-minus-val scores,
the tuning times) and the searches' journals (the trials, for the figures); the findings are
worded from the numbers. The search itself is sim.tune's.
"""
from __future__ import annotations

import dataclasses
import json
import shutil
import time
from pathlib import Path
from statistics import median

import numpy as np

from robmot.config import VARIANTS, preset
from sim.base.detectors import DETECTOR_NAMES, DETECTORS
from sim.base.pool import worker_pool
from sim.experiments.kitti_val import val_sequences
from sim.io import vendored
from sim.io.files import write_atomic
from sim.io.outdir import TUNED_REPORT, staged
from sim.kitti.evaluate import KittiEvaluation
from sim.kitti.splits import TRAIN_MINUS_VAL
from sim.kitti.track import track_folder
from sim.metrics.units import UNITS, in_percent, read_json, to_percent
from sim.trackers.preset_file import read_preset_file
from sim.tune.driver import TuneRequest, _shown, tune
from sim.tune.plots import COLOURS, _pyplot, _save, search_figure, tradeoff_figure
from sim.tune.search import db_path, read_trials, search_seconds
from sim.tune.space import Space

BUDGET = 200
SEED = 0
SIM_BUDGET = 60
SIM_SCENARIOS = ("parked_drift", "dense_traffic")
SIM_SEEDS = 3
FIXED = {"output": "online"}
KEEP = ("HOTA", "DetA", "AssA", "MOTA", "IDF1", "IDSW", "FP", "FN", "TP")


def preset_path(out_dir: Path, det: str) -> Path:
    return Path(out_dir) / f"{det}-online.yaml"


def request(det: str, out_dir: Path, budget: int = BUDGET, workers: int = 2):
    out = preset_path(out_dir, det)
    det_dir, calib = vendored.detections(det), vendored.CALIB
    command = (f"robmot tune --detections {_shown(det_dir)} --calib {_shown(calib)} "
               f"--preset {det} --set output=online"
               + (f" --budget {budget}" if budget != BUDGET else "")
               + f" --workers {workers} --out {_shown(out)}")
    return TuneRequest(out=out, preset=det, sets=dict(FIXED), detections=det_dir, calib=calib,
                       split="train-minus-val", budget=budget, seed=SEED, workers=workers,
                       command=command, figure=False)


def sim_path(out_dir: Path, det: str) -> Path:
    return Path(out_dir) / f"{det}-sim.yaml"


def sim_request(det: str, out_dir: Path, budget: int = SIM_BUDGET, workers: int = 2):
    """The same start and fixed fields, tuned in simulation instead: SIM_SCENARIOS × 3 seeds
    with the detector's noise profile (sim.sensor.PROFILES)."""
    out = sim_path(out_dir, det)
    command = (f"robmot tune --scenarios {','.join(SIM_SCENARIOS)} --seeds {SIM_SEEDS} "
               f"--profile {det} --preset {det} --set output=online --budget {budget} "
               f"--workers {workers} --out {_shown(out)}")
    return TuneRequest(out=out, preset=det, sets=dict(FIXED), scenarios=SIM_SCENARIOS,
                       seeds=SIM_SEEDS, profile=det, budget=budget, seed=SEED, workers=workers,
                       command=command, figure=False)


def check_path(out_dir: Path, det: str, budget: int) -> Path:
    return Path(out_dir) / f"{det}-online-{budget}.yaml"


def check_budget(out_dir: Path, budget: int, workers: int = 2, progress=None,
                 detectors=DETECTORS) -> None:
    """Does a longer search move the result? Each 200-trial search, copied, resumed to
    `budget` trials (the same settings, so the same first trials); the shipped presets stay
    the 200-trial ones."""


    for det in detectors:
        req = request(det, out_dir, BUDGET, workers)
        out = check_path(out_dir, det, budget)
        if not db_path(out).exists():
            shutil.copyfile(db_path(req.out), db_path(out))
        req = dataclasses.replace(req, out=out, budget=budget,
                                  command=req.command.replace(
                                      f"--out {req.out}", f"--budget {budget} --out {out}"))
        tune(req, (lambda t, b, n, total, d=det: progress(f"{d}-{budget}", t, b, n, total))
             if progress else None)


def tune_all(out_dir: Path, budget: int = BUDGET, workers: int = 2, progress=None,
             detectors=DETECTORS, sim_budget: int = SIM_BUDGET) -> dict:
    """Step 1 for every detector, on real data and in simulation:
    {"<det>" or "<det>-sim": {"wall_s", "ran", "resumed", "workers", "trial_s", ...}}."""
    out = {}
    reqs = [(det, request(det, out_dir, budget, workers)) for det in detectors]
    reqs += [(f"{det}-sim", sim_request(det, out_dir, sim_budget, workers)) for det in detectors]
    for det, req in reqs:
        t0 = time.perf_counter()
        res = tune(req, (lambda t, b, n, total, d=det: progress(d, t, b, n, total)) if progress
                   else None)
        o = res.outcome
        out[det] = {"wall_s": round(time.perf_counter() - t0, 1), "ran": o.ran,
                    "resumed": o.resumed, "workers": o.workers, "trial_s": round(o.trial_s, 3),
                    "best_trial": o.best.number, "preset_file": str(res.preset_file)}
    return out


# ----------------------------------------------------------------------------------------
# step 2: score on val (and on train-minus-val), after every search is done

# name -> (what it is, how its TrackerConfig is made from the detector and its tuned file)
RUNS = {
    "robmot": "the paper's appendix preset, online (the paper's formulation)",
    "tuned-online": "the tuned preset `<det>-online`, online",
    "robmot-code": "the authors' code choices: retrospective output, max(s, 1), greedy, "
                   "detection box",
    "robmot-code-online": "the same code choices and appendix thresholds, online output",
    "tuned-retrospective": "the tuned thresholds with retrospective output (what waiting for "
                           "confirmation still costs them)",
    "tuned-sim": "thresholds tuned in simulation (no labels), online",
}
SPLITS = ("val", "train-minus-val")


def run_config(det: str, name: str, tuned, sim):
    if name == "robmot":
        return preset(det)
    if name == "robmot-code":
        return preset(det, **VARIANTS["robmot-code"])
    if name == "robmot-code-online":
        return preset(det, **{**VARIANTS["robmot-code"], "output": "online"})
    if name == "tuned-online":
        return tuned
    if name == "tuned-sim":
        return sim
    return tuned.replace(output="retrospective")


_EVALS: dict = {}


def _score_job(det: str, name: str, split: str, config, tracks_root: str) -> dict:
    """Track `split` with `config` and score it (no range bins); one KittiEvaluation per
    split per worker."""
    seqs = val_sequences(det) if split == "val" else TRAIN_MINUS_VAL
    if split not in _EVALS:
        _EVALS[split] = KittiEvaluation(split=split)
    folder = Path(tracks_root) / split / det / name
    track_folder(vendored.detections(det), folder, config, calib_dir=vendored.CALIB,
                 sequences=seqs)
    c = _EVALS[split].evaluate(folder, seqs, by_range=False).combined
    return {"detector": det, "name": name, "split": split,
            "summary": in_percent({k: c.summary[k] for k in KEEP}),     # rates in percent
            "latency": c.measures["confirm_latency_frames"],
            "never_reported": c.measures["label_tracks_never_reported"],
            "label_tracks": c.measures["label_tracks"], "sequences": len(seqs)}


def cpp_hota() -> dict:
    """Val HOTA (percent) of the authors' C++ rows (data/kitti/reference/authors-cpp), which
    `robmot track --tracker robmot-code` writes row for row (reports/kitti_real)."""
    with KittiEvaluation(split="val") as ev:
        return {d: to_percent(ev.evaluate(vendored.reference("authors-cpp", d), val_sequences(d),
                                          by_range=False).combined.summary["HOTA"])
                for d in DETECTORS}


def score_all(work_dir: Path, workers: int = 2, check: int = 0,
              detectors=DETECTORS) -> list[dict]:

    jobs = []
    for det in detectors:
        tuned = read_preset_file(preset_path(work_dir, det)).config
        sim = read_preset_file(sim_path(work_dir, det)).config
        jobs += [(det, name, split, run_config(det, name, tuned, sim)) for name in RUNS
                 for split in SPLITS]
        if check:
            longer = read_preset_file(check_path(work_dir, det, check)).config
            jobs += [(det, f"tuned-online-{check}", split, longer) for split in SPLITS]
    root = str(Path(work_dir) / "tracks")

    with worker_pool(workers) as pool:
        futs = [pool.submit(_score_job, *j, root) for j in jobs]
        return [f.result() for f in futs]


# ----------------------------------------------------------------------------------------
# the whole experiment

def run(work_dir: Path, budget: int = BUDGET, workers: int = 2, progress=None,
        sim_budget: int = SIM_BUDGET, check: int = 0) -> dict:
    """Steps 1 and 2 (and the budget check when `check` > budget); the results, also in
    WORK/results.json (the scores and cpp_hota in percent, the `units` field says so; the
    searches' trial values stay Optuna's fractions, docs/testbed.md "Units")."""
    work_dir = Path(work_dir)
    times = tune_all(work_dir, budget, workers, progress, sim_budget=sim_budget)
    if check > budget:
        check_budget(work_dir, check, workers, progress)
    t0 = time.perf_counter()
    scores = score_all(work_dir, workers, check if check > budget else 0)
    res = {"tuning": times, "scores": scores, "cpp_hota": cpp_hota(),
           "score_s": round(time.perf_counter() - t0, 1),
           "budget": budget, "sim_budget": sim_budget, "workers": workers,
           "sim": {"scenarios": list(SIM_SCENARIOS), "seeds": SIM_SEEDS},
           "check_budget": check if check > budget else None, "units": dict(UNITS)}
    write_atomic(work_dir / "results.json", json.dumps(res, indent=1) + "\n")
    return res


def read_results(path) -> dict:
    """The results of run() back from WORK/results.json (write_report on them writes the
    report the run wrote); one written before rates were percent (no `units` field: the
    scores' HOTA, DetA, AssA, MOTA, IDF1 and cpp_hota as fractions) is converted; another
    `units` is a ConfigError naming the file and the field."""
    return read_json(path, _in_percent)


def _in_percent(data: dict) -> dict:
    return {**data, "scores": in_percent(data["scores"]),
            "cpp_hota": {d: to_percent(v) for d, v in (data.get("cpp_hota") or {}).items()}
            if data.get("cpp_hota") is not None else None,
            "units": dict(UNITS)}


def online_tuning(work_dir: Path, report_dir: Path, budget: int = BUDGET, workers: int = 2,
                  progress=None, command: str = "robmot tune-online",
                  sim_budget: int = SIM_BUDGET, check: int = 0) -> Path:
    """Steps 1-3 (and the budget check when `check` > budget): run, then write_report;
    results in WORK/results.json, the report in REPORT/."""
    res = run(work_dir, budget, workers, progress, sim_budget=sim_budget, check=check)
    return write_report(res, Path(work_dir), Path(report_dir), command)


# ----------------------------------------------------------------------------------------
# step 3: the report

SHOWN = {"robmot": "robmot (paper presets, online)", "tuned-online": "tuned online",
         "robmot-code": "robmot-code (retrospective)",
         "robmot-code-online": "robmot-code choices, online",
         "tuned-retrospective": "tuned thresholds, retrospective",
         "tuned-sim": "tuned in simulation, online"}
TARGET = 1.0           # within 1 HOTA point of robmot-code (scores in percent)


def _get(res, det, name, split="val") -> dict:
    return next(r for r in res["scores"] if (r["detector"], r["name"], r["split"])
                == (det, name, split))


def _h(res, det, name, split="val", key="HOTA") -> float:
    return _get(res, det, name, split)["summary"][key]


def _pct(v) -> str:       # percent; always a number here (kitti_val.pct prints None as –)
    return f"{v:.2f}"


def _d(a, b) -> str:      # a difference of percent values, in points
    return f"{round(a - b, 2) + 0.0:+.2f}"


def write_report(res: dict, work_dir: Path, report_dir: Path, command: str) -> Path:
    """report_dir/README.md, its figures and presets/, as a published report (replaced whole;
    a folder that is not one is refused)."""
    with staged(report_dir, TUNED_REPORT, "--out") as tmp:
        _write(res, work_dir, tmp, command)
    return report_dir / "README.md"


def _write(res: dict, work_dir: Path, report_dir: Path, command: str) -> None:
    (report_dir / "presets").mkdir()
    files, trials, spaces, secs = {}, {}, {}, {}
    for det in DETECTORS:
        for key, src in (
            (det, preset_path(work_dir, det)),
            (f"{det}-sim", sim_path(work_dir, det)),
        ):
            shutil.copyfile(src, report_dir / "presets" / src.name)
            files[key] = read_preset_file(src)
            trials[key] = read_trials(db_path(src))
            spaces[key] = Space.from_dict(files[key].tuned["space"])
            secs[key] = search_seconds(db_path(src))
    extra = 0.0       # the budget check: its trials beyond the copied ones
    if res.get("check_budget"):
        extra = sum(search_seconds(db_path(check_path(work_dir, d, res["check_budget"])))
                    - secs[d] for d in DETECTORS)
    res = {**res, "total_min": (sum(secs.values()) + extra) / 60}
    figs = _figures(res, trials, spaces, report_dir)
    md = "\n".join(_sections(res, files, trials, secs, figs, command)) + "\n"
    (report_dir / "README.md").write_text(md, encoding="utf-8")


# ----------------------------------------------------------------------------------------
def _figures(res, trials, spaces, out: Path) -> dict:
    figs = {"bars": _bars(res, out / "fig_val_hota.png").name,
            "tradeoff": tradeoff_figure(
                out / "fig_tradeoff.png", {DETECTOR_NAMES[d]: trials[d] for d in DETECTORS},
                "HOTA", "FP boxes (evaluation)",
                "Trials on train-minus-val: HOTA against confirmation latency and FP "
                "(star: tuned, square: appendix preset online, cross: robmot-code)",
                refs={DETECTOR_NAMES[d]: _ref(res, d) for d in DETECTORS},
                ref_label="robmot-code (retrospective)").name,
            "sim": tradeoff_figure(
                out / "fig_tradeoff_sim.png",
                {DETECTOR_NAMES[d]: trials[f"{d}-sim"] for d in DETECTORS}, "HOTA",
                "ghost frames reported",
                "Every trial in simulation (parked_drift + dense_traffic, 3 seeds, the "
                "detector's profile): mean HOTA against latency and ghost frames").name}
    for det in DETECTORS:
        figs[det] = search_figure(out / f"fig_fields_{det}.png", trials[det], spaces[det],
                                  "HOTA", "FP boxes (evaluation)",
                                  f"{DETECTOR_NAMES[det]}: HOTA on train-minus-val of each of "
                                  f"{len(trials[det])} trials").name
    return figs


def _ref(res, det) -> tuple:
    r = _get(res, det, "robmot-code", "train-minus-val")
    return r["latency"], r["summary"]["FP"], r["summary"]["HOTA"]      # HOTA in percent


def _bars(res, path: Path) -> Path:


    plt = _pyplot()
    fig, ax = plt.subplots(figsize=(8.5, 4.4))
    x = np.arange(len(DETECTORS))
    w = 0.8 / len(RUNS)
    for i, name in enumerate(RUNS):
        vals = [_h(res, d, name) for d in DETECTORS]                 # percent
        ax.bar(x + (i - (len(RUNS) - 1) / 2) * w, vals, w, label=SHOWN[name],
               color=COLOURS[i], hatch="//" if name == "tuned-retrospective" else None,
               alpha=0.6 if name == "tuned-retrospective" else 1.0)
    ax.set_xticks(x, [DETECTOR_NAMES[d] for d in DETECTORS])
    ax.set_ylabel("HOTA on KITTI val [%]")
    ax.set_ylim(50, 90)
    ax.grid(axis="y", alpha=0.3)
    ax.legend(fontsize=7, ncol=3, loc="upper center", bbox_to_anchor=(0.5, -0.08))
    return _save(fig, plt, path, "Thresholds fitted on train-minus-val, scored on val "
                 "(CasA without 0019)")


# ----------------------------------------------------------------------------------------
def _sections(res, files, trials, secs, figs, command) -> list[str]:
    names = [DETECTOR_NAMES[d] for d in DETECTORS]
    total_min = res["total_min"]
    space = files[DETECTORS[0]].tuned["space"]
    L = ["# An online RobMOT as good as the retrospective one? `robmot tune` per detector", "",
         f"Regenerate: `{command}` (its searches took {total_min:.0f} min on 2 shared cores "
         "the first time; they are stored beside their preset files in the work folder, "
         "`out/online_tuning/` by default, so a rerun only rescores and rewrites this folder, "
         "under two minutes).", "",
         "The paper calls RobMOT online, but its KITTI numbers come from the authors' code, "
         "which reports every frame of a track once it is confirmed, frames from before the "
         "confirmation included — a choice an online tracker cannot make. Here the thresholds "
         "of the paper's online formulation are fitted to each detector by `robmot tune` and "
         "the result is scored against both.", "",
         "## Conditions", "",
         "- **Data and scoring** as in [`reports/kitti_real`](../kitti_real/README.md): the "
         "vendored KITTI tracking training labels and four detectors' outputs, no ego poses, "
         "`robmot eval` (TrackEval Kitti2DBox, Car, HOTA over its 19 thresholds); **val** = "
         "0001 0006 0008 0010 0012 0013 0014 0015 0016 0018 0019, CasA without 0019 (absent "
         "from its files).",
         "- **Tuning** on **train-minus-val** only (0000 0002 0003 0004 0005 0007 0009 0011 0017 "
         f"0020): `robmot tune --preset <det> --set output=online`, objective HOTA of the "
         f"combined split, {res['budget']} trials (Optuna TPE, multivariate, seed 0, trial 0 = "
         "the appendix preset), batches of 2 on 2 worker processes. The val split was scored "
         "once, after the four searches had finished; no choice was made on it.",
         "- **Searched**: every threshold the paper's validity mechanism uses — " + ", ".join(
             f"`{k}`" for k in space) + " — in ranges drawn from the detector's score "
         "distribution where a field is in score units (see `sim/tune/space.py`); fixed: "
         "`output=online`, D_t, the filter, Hungarian association, the paper's validity "
         "score s (a score ≤ `score_floor` counts as the floor; a floor of 1 is the code's "
         "max(s, 1)).",
         "- **FP is the real-data stand-in for ghost frames reported**: real detections carry "
         "no ghost provenance, so the false-positive boxes of the evaluation (every reported "
         "box no label matches at IoU 0.5) are the counterpart of the testbed's "
         "`ghost_frames_reported`.",
         "- **Latency**: frames from a label track's first evaluated frame to the first frame a "
         "reported box matches it (mean over label tracks ever matched).", "",
         f"![val HOTA]({figs['bars']})", ""]
    # headline
    L += ["## Headline: HOTA on KITTI val", "",
          "| detector | " + " | ".join(SHOWN[n] for n in RUNS) + " | tuned − robmot-code | "
          "tuned − robmot |", "|---|" + "---|" * (len(RUNS) + 2)]
    for d in DETECTORS:
        cells = [_pct(_h(res, d, n)) for n in RUNS]
        gap = _h(res, d, "tuned-online") - _h(res, d, "robmot-code")
        mark = " ✓" if gap >= -TARGET else ""
        L.append(
            f"| {DETECTOR_NAMES[d]} | "
            + " | ".join(cells)
            + f" | **{_d(_h(res, d, 'tuned-online'), _h(res, d, 'robmot-code'))}**{mark} | "
            f"{_d(_h(res, d, 'tuned-online'), _h(res, d, 'robmot'))} |"
        )
    L += ["", "✓: within 1 HOTA point of `robmot-code` (the issue's target). The tuned online "
          "presets are `robmot.config.PRESETS['<det>-online']` (`robmot track --preset "
          "casa-online`), the same values as the files in [`presets/`](presets/).", ""]
    if res.get("cpp_hota"):
        c = res["cpp_hota"]
        L += ["Every run here is written as `robmot track` writes by default (the detector's own "
              "2D box, every reported row), so `robmot-code` above is the code's tracker choices "
              "with that writing. Written exactly as the authors' C++ writes (its projected 2D "
              "boxes and output rule, `robmot track --tracker robmot-code`: the C++'s rows, "
              "row for row, [`reports/kitti_real`](../kitti_real/README.md)) it scores " +
              ", ".join(f"{DETECTOR_NAMES[d]} {_pct(c[d])}" for d in DETECTORS) +
              "; against those the tuned online presets are " +
              ", ".join(f"{_d(_h(res, d, 'tuned-online'), c[d])}" for d in DETECTORS) + ".",
              ""]
    L += ["## What it found", ""] + _findings(res, files) + [""]
    # detail per run
    L += ["## Every run", "", "| detector | split | run | HOTA | DetA | AssA | MOTA | IDF1 | "
          "IDSW | FP | FN | latency [frames] | never reported |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for d in DETECTORS:
        for split in ("val", "train-minus-val"):
            for n in RUNS:
                r = _get(res, d, n, split)
                s = r["summary"]
                L.append(f"| {DETECTOR_NAMES[d]} | {split} | {SHOWN[n]} | {_pct(s['HOTA'])} | "
                         f"{_pct(s['DetA'])} | {_pct(s['AssA'])} | {_pct(s['MOTA'])} | "
                         f"{_pct(s['IDF1'])} | {s['IDSW']} | {s['FP']} | {s['FN']} | "
                         f"{r['latency']:.1f} | {r['never_reported']} of {r['label_tracks']} |")
    L.append("")
    # thresholds
    L += ["## The thresholds", "", "Appendix preset → tuned (4 significant digits).", "",
          "| field | " + " | ".join(names) + " |", "|---|" + "---|" * len(DETECTORS)]
    for k in space:
        cells = []
        for d in DETECTORS:
            a, b = getattr(preset(d), k), files[d].config.__getattribute__(k)
            cells.append(f"{a:g} → **{b:g}**")
        L.append(f"| `{k}` | " + " | ".join(cells) + " |")
    L.append("")
    # floor
    L += ["## Where the floor is, and why", ""] + _floor(res, files, trials) + [""]
    L += [f"![trade-off]({figs['tradeoff']})", ""]
    L += _check(res)
    # cost
    L += ["## Tuning cost", "", f"{res['workers']} worker processes each.", "",
          "| search | trials | time [min] | median per trial [s] | best trial | objective on "
          "the tuning data: appendix → tuned |", "|---|---|---|---|---|---|"]
    for key in [d for d in DETECTORS] + [f"{d}-sim" for d in DETECTORS]:
        f = files[key].tuned
        det = key.split("-")[0]
        what = DETECTOR_NAMES[det] + (" (simulation)" if key.endswith("-sim") else "")
        med = median(x.record["seconds"] for x in trials[key])
        L.append(f"| {what} | {f['trials']} | {secs[key] / 60:.1f} | {med:.2f} | "
                 f"{f['best_trial']} | {_pct(f['start_value'])} → {_pct(f['value'])} |")
    L += ["", "Time: how long each search ran (the union of its trials' intervals, so a "
          "search resumed later counts only its running time), on this 2-core machine shared "
          "with other work; per trial: the worker's seconds to track and score (real: the ten "
          "train-minus-val sequences + `KittiEvaluation.evaluate` without range bins, one "
          "evaluation object per worker; simulation: six runs of the testbed).", ""]
    # simulation
    sc, n_seeds = ", ".join(res["sim"]["scenarios"]), res["sim"]["seeds"]
    L += ["## Tuned in simulation, scored on real val", "",
          f"`robmot tune --scenarios {','.join(res['sim']['scenarios'])} --seeds {n_seeds} "
          "--profile <det> --preset <det> --set output=online`: the same start, fixed fields "
          f"and searched fields, {res['sim_budget']} trials; a trial runs {sc} × {n_seeds} "
          "seeds with the detector's noise profile (`sim.sensor.PROFILES`, fitted to these "
          "detections' scores) and its objective is the mean HOTA of the runs. No label is "
          "read: this is the path for a detector without labelled data. The profiles are "
          "first fits (another issue refits them), so read this as a check of the path, not "
          "as a sim-to-real result.", "",
          "| detector | HOTA in simulation: appendix → tuned | val HOTA: robmot | tuned in "
          "simulation | tuned on train-minus-val | " + " | ".join(f"`{k}`" for k in space)
          + " |", "|---|---|---|---|---|" + "---|" * len(space)]
    for d in DETECTORS:
        f = files[f"{d}-sim"]
        L.append(f"| {DETECTOR_NAMES[d]} | {_pct(f.tuned['start_value'])} → "
                 f"{_pct(f.tuned['value'])} | {_pct(_h(res, d, 'robmot'))} | "
                 f"**{_pct(_h(res, d, 'tuned-sim'))}** | {_pct(_h(res, d, 'tuned-online'))} | "
                 + " | ".join(f"{getattr(f.config, k):g}" for k in space) + " |")
    L += ["", f"![simulation trade-off]({figs['sim']})", "",
          "In simulation the ghost axis is the testbed's own: frames in which a track made of "
          "ghost detections (known from the detector model's provenance) is reported.", ""]
    # per-field figures
    L += ["## HOTA against each field", "",
          "One dot per trial on train-minus-val; the axes span the searched range."]
    for d in DETECTORS:
        L += ["", f"### {DETECTOR_NAMES[d]}", "", f"![{DETECTOR_NAMES[d]}]({figs[d]})"]
    L += ["", "## Redo one search", ""]
    for d in DETECTORS:
        L.append(f"- {DETECTOR_NAMES[d]}: `{files[d].tuned['command']}`")
    return L


def _floor(res, files, trials) -> list[str]:
    """Sentences from the numbers: per detector the gap to the code, latency and FP, what
    retrospective output would add to the tuned thresholds, what the code's thresholds give
    online, and the fastest trials' price in FP."""
    h = lambda r: r["summary"]["HOTA"]  # noqa: E731
    out = ["`robmot-code` gets its HOTA from two things together: a high α_legit that keeps "
           "short-lived tracks — mostly false ones — out of the output altogether, and "
           "retrospective output that hands back the frames the wait cost. Online the two pull "
           "apart: wait for α_legit and the first frames of every track are lost; confirm at "
           "once and the false tracks' frames are reported. The numbers, on val unless said:",
           ""]
    for d in DETECTORS:
        n = DETECTOR_NAMES[d]
        on, code = _get(res, d, "tuned-online"), _get(res, d, "robmot-code")
        code_on, retro = _get(res, d, "robmot-code-online"), _get(res, d, "tuned-retrospective")
        paper = _get(res, d, "robmot")
        code_t = _get(res, d, "robmot-code", "train-minus-val")
        gap = h(on) - h(code)
        cfg = files[d].config
        ts = sorted(trials[d], key=lambda x: -x.value)
        top = [x for x in ts if x.value >= ts[0].value - 0.5]       # trial values: percent
        lat = [x for x in ts if x.record.get("latency") is not None]
        fast = [x for x in lat if x.record["latency"] <= code_t["latency"]]
        s = (f"- **{n}**: tuned online {_pct(h(on))} against robmot-code {_pct(h(code))} "
             f"(**{_d(h(on), h(code))}**{', within the target' if gap >= -TARGET else ''}). "
             f"The code's choices with its appendix thresholds but online output score "
             f"{_pct(h(code_on))} (latency {code_on['latency']:.1f} frames) and the paper's "
             f"presets online {_pct(h(paper))} ({paper['latency']:.1f} frames); the tuned "
             f"thresholds wait {on['latency']:.1f} frames (robmot-code {code['latency']:.1f}) "
             f"for {on['summary']['FP']} FP boxes (robmot-code {code['summary']['FP']}) and "
             f"{on['summary']['FN']} FN ({code['summary']['FN']}), IDSW "
             f"{on['summary']['IDSW']} ({code['summary']['IDSW']}). Reported retrospectively "
             f"they would score {_pct(h(retro))} ({_d(h(retro), h(on))}).")
        if cfg.alpha_legit < cfg.alpha_nconf:
            s += (f" Their α_legit ({cfg.alpha_legit:g}) is below α_nconf ({cfg.alpha_nconf:g}): "
                  "a track born from a detection that passes the gate is confirmed at birth, "
                  "so the validity sum delays nothing; what is left of the mechanism is the "
                  "gate's band (α_conf, α_nconf), which only extends confirmed tracks, and "
                  "σ_est_certainty, which ends them.")
        s += (f" On train-minus-val, {len(top)} of {len(ts)} trials lie within 0.5 of the best "
              f"({_pct(ts[0].value)}; robmot-code {_pct(h(code_t))})")
        if fast:
            b = max(fast, key=lambda x: x.value)
            s += (f"; the best trial as quick as robmot-code (latency ≤ "
                  f"{code_t['latency']:.1f}) scores {_pct(b.value)} and reports "
                  f"{b.record['FP']} FP boxes (robmot-code {code_t['summary']['FP']}).")
        elif lat:
            q = min(lat, key=lambda x: x.record["latency"])
            s += (f"; no trial was as quick as robmot-code ({code_t['latency']:.1f} frames): the "
                  f"quickest waits {q.record['latency']:.1f} frames, scores "
                  f"{_pct(q.value)} and "
                  f"reports {q.record['FP']} FP boxes (robmot-code {code_t['summary']['FP']}).")
        out.append(s)
    return out


def _findings(res, files) -> list[str]:
    h = lambda d, n: _h(res, d, n)  # noqa: E731
    gaps = {d: h(d, "tuned-online") - h(d, "robmot-code") for d in DETECTORS}
    hit = [DETECTOR_NAMES[d] for d in DETECTORS if gaps[d] >= -TARGET]
    miss = [d for d in DETECTORS if gaps[d] < -TARGET]
    gain = [h(d, "tuned-online") - h(d, "robmot") for d in DETECTORS]
    birth = [DETECTOR_NAMES[d] for d in DETECTORS
             if files[d].config.alpha_legit < files[d].config.alpha_nconf]
    out = [f"- **Against robmot-code (retrospective)**: the tuned online tracker is within 1 "
           f"HOTA point on {len(hit)} of {len(DETECTORS)} detectors"
           + (f" ({', '.join(hit)})" if hit else "") + "; "
           + ", ".join(f"{DETECTOR_NAMES[d]} {_d(h(d, 'tuned-online'), h(d, 'robmot-code'))}"
                       for d in DETECTORS) + "."]
    if miss:
        out.append("  Where it is not (" + ", ".join(DETECTOR_NAMES[d] for d in miss) + "), "
                   "*Where the floor is* below shows why: as quick as the code, an online tracker "
                   "reports far more false boxes; as careful, it loses the first frames.")
    out.append(f"- **Against the paper's presets online (`robmot`)**: {_span(gain)} HOTA, "
               "from thresholds alone (same filter, association, validity formula and D_t).")
    if birth:
        out.append(f"- **What online wants**: on {len(birth)} of {len(DETECTORS)} detectors "
                   f"({', '.join(birth)}) the tuned α_legit is below α_nconf, so a track is "
                   "confirmed by the first detection that passes the gate: online, the "
                   "validity sum is worth less than a two-level score gate (a high birth "
                   "threshold α_nconf, a lower one α_conf for detections near confirmed tracks) "
                   "and a longer cache (σ_est_certainty "
                   + _range([files[d].config.sigma_est_certainty for d in DETECTORS])
                   + " m² against the appendix's 4).")
    sim = [h(d, "tuned-sim") - h(d, "robmot") for d in DETECTORS]
    worse = [d for d, x in zip(DETECTORS, sim, strict=False) if x < 0]
    out.append(f"- **Tuned in simulation** (no labels): {_span(sim)} HOTA on val against the "
               "paper's presets" + ("; worse on " + ", ".join(
                   f"{DETECTOR_NAMES[d]} ({_get(res, d, 'tuned-sim')['summary']['FP']} FP boxes "
                   f"against {_get(res, d, 'tuned-online')['summary']['FP']} tuned on real data)"
                   for d in worse) + ": thresholds fitted to a simulated detector that does not "
                   "match the real one well enough" if worse else "") + ".")
    return out


def _range(vals) -> str:
    return f"{min(vals):.3g}–{max(vals):.3g}"


def _span(vals) -> str:
    vals = [round(v, 2) + 0.0 for v in vals]          # differences in points
    lo, hi = min(vals), max(vals)
    return f"{lo:+.2f}" if abs(hi - lo) < 1e-9 else f"{lo:+.2f} to {hi:+.2f}"


def _check(res) -> list[str]:
    n = res.get("check_budget")
    if not n:
        return []
    L = [f"## Does a longer search move it? {n} trials", "",
         f"Each search, copied and resumed from its {res['budget']} trials to {n} (same seed "
         f"and settings, so the same first {res['budget']} trials). For information only: the "
         f"shipped presets stay the {res['budget']}-trial ones, and nothing here was chosen on "
         "val.", "",
         f"| detector | train-minus-val: {res['budget']} trials | {n} trials | val: "
         f"{res['budget']} trials | {n} trials | robmot-code on val |",
         "|---|---|---|---|---|---|"]
    for d in DETECTORS:
        a, b = _h(res, d, "tuned-online", "train-minus-val"), \
            _h(res, d, f"tuned-online-{n}", "train-minus-val")
        c, e = _h(res, d, "tuned-online"), _h(res, d, f"tuned-online-{n}")
        L.append(f"| {DETECTOR_NAMES[d]} | {_pct(a)} | {_pct(b)} ({_d(b, a)}) | {_pct(c)} | "
                 f"{_pct(e)} ({_d(e, c)}) | {_pct(_h(res, d, 'robmot-code'))} |")
    moved = [_h(res, d, f"tuned-online-{n}", "train-minus-val")
             - _h(res, d, "tuned-online", "train-minus-val") for d in DETECTORS]
    L += ["", f"Doubling the budget moves the best HOTA on train-minus-val by {_span(moved)}"
          + (f": the {res['budget']}-trial searches already sit on their plateau, so the gaps "
             "to `robmot-code` above are not a matter of search effort."
             if max(moved) < 0.5 else ": a longer search still finds better thresholds.")]
    return L + [""]
