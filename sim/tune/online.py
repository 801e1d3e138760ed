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
"""
from __future__ import annotations

import json
import time
from pathlib import Path

from sim.base.detectors import DETECTORS
from sim.experiments.kitti_val import val_sequences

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
    from sim.io import vendored
    from sim.tune.driver import TuneRequest, _shown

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
    from sim.tune.driver import TuneRequest, _shown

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
    import dataclasses
    import shutil

    from sim.tune.driver import tune
    from sim.tune.search import db_path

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
    from sim.tune.driver import tune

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
    from robmot.config import VARIANTS, preset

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
    from sim.kitti.track import track_folder
    from sim.eval.kitti import KittiEvaluation
    from sim.eval.splits import TRAIN_MINUS_VAL
    from sim.io import vendored

    seqs = val_sequences(det) if split == "val" else TRAIN_MINUS_VAL
    if split not in _EVALS:
        _EVALS[split] = KittiEvaluation(split=split)
    folder = Path(tracks_root) / split / det / name
    track_folder(vendored.detections(det), folder, config, calib_dir=vendored.CALIB,
                 sequences=seqs)
    c = _EVALS[split].evaluate(folder, seqs, by_range=False).combined
    return {"detector": det, "name": name, "split": split,
            "summary": {k: c.summary[k] for k in KEEP},
            "latency": c.measures["confirm_latency_frames"],
            "never_reported": c.measures["label_tracks_never_reported"],
            "label_tracks": c.measures["label_tracks"], "sequences": len(seqs)}


def cpp_hota() -> dict:
    """Val HOTA of the authors' C++ rows (data/kitti/reference/authors-cpp), which
    `robmot track --tracker robmot-code` writes row for row (reports/kitti_real)."""
    from sim.eval.kitti import KittiEvaluation
    from sim.io import vendored

    with KittiEvaluation(split="val") as ev:
        return {d: ev.evaluate(vendored.reference("authors-cpp", d), val_sequences(d),
                               by_range=False).combined.summary["HOTA"] for d in DETECTORS}


def score_all(work_dir: Path, workers: int = 2, check: int = 0,
              detectors=DETECTORS) -> list[dict]:
    from sim.io.preset_file import read_preset_file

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
    from sim.pool import worker_pool

    with worker_pool(workers) as pool:
        futs = [pool.submit(_score_job, *j, root) for j in jobs]
        return [f.result() for f in futs]


# ----------------------------------------------------------------------------------------
# the whole experiment

def online_tuning(work_dir: Path, report_dir: Path, budget: int = BUDGET, workers: int = 2,
                  progress=None, command: str = "robmot tune-online",
                  sim_budget: int = SIM_BUDGET, check: int = 0) -> Path:
    """Steps 1-3 (and the budget check when `check` > budget); results in
    WORK/results.json, the report in REPORT/."""
    work_dir, report_dir = Path(work_dir), Path(report_dir)
    times = tune_all(work_dir, budget, workers, progress, sim_budget=sim_budget)
    if check > budget:
        check_budget(work_dir, check, workers, progress)
    t0 = time.perf_counter()
    scores = score_all(work_dir, workers, check if check > budget else 0)
    res = {"tuning": times, "scores": scores, "cpp_hota": cpp_hota(),
           "score_s": round(time.perf_counter() - t0, 1),
           "budget": budget, "sim_budget": sim_budget, "workers": workers,
           "sim": {"scenarios": list(SIM_SCENARIOS), "seeds": SIM_SEEDS},
           "check_budget": check if check > budget else None}
    from sim.io.files import write_atomic

    write_atomic(work_dir / "results.json", json.dumps(res, indent=1) + "\n")
    from sim.tune.report import write_report

    return write_report(res, work_dir, report_dir, command)
