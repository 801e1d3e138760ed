"""What `robmot eval` (sim/cli/eval.py, its options, help and tables) computes, as a library:
the 2D evaluation of a tracks folder with its missing-sequence warnings as notes (`evaluate`;
its labels and split checked before there are tracks: `check_evaluation`),
the 3D one (`evaluate_3d`), and the one JSON object `robmot eval --json` prints (`json_of`).
The evaluations themselves are sim.kitti.evaluate's and sim.kitti.eval3d's."""
from __future__ import annotations

import sys
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any

from sim.kitti.evaluate import (
    MISSING_RULES,
    KittiEvaluation,
    KittiResult,
    MissingSequenceWarning,
    evaluate_folder,
)
from sim.metrics.units import for_output

if TYPE_CHECKING:
    from sim.kitti.eval3d import Eval3DResult

Note = Callable[[str], None]


def _stderr(line: str) -> None:
    print(line, file=sys.stderr)


def check_evaluation(labels: str | Path | None, split: str,
                     calib: str | Path | None) -> None:
    """The split and the labels (and calibration) of an evaluation, checked before the tracks
    exist (`robmot track --eval`: a typo costs no tracking run); a UserError if they fail."""
    KittiEvaluation(labels, split, calib).close()


def evaluate(tracks_dir: str | Path, labels: str | Path | None, calib: str | Path | None,
             split: str, by_range: bool = True, missing: str = "skip",
             note: Note = _stderr) -> KittiResult:
    """The 2D evaluation (sim.kitti.evaluate.evaluate_folder), each missing-sequence warning
    handed to `note` as a line "warning: ..." (default: printed on stderr), other warnings
    shown as Python shows them."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", MissingSequenceWarning)
        result = evaluate_folder(tracks_dir, labels, split, calib, by_range=by_range,
                                 missing=missing)
    for w in caught:
        if issubclass(w.category, MissingSequenceWarning):
            note(f"warning: {w.message}")
        else:
            warnings.showwarning(w.message, w.category, w.filename, w.lineno)
    return result


def evaluate_3d(tracks_dir: str | Path, labels: str | Path | None, split: str,
                missing: str = "skip", warn: bool = True, note: Note = _stderr) -> Eval3DResult:
    """The 3D evaluation (sim.kitti.eval3d); names the split sequences without a file to
    `note` when `warn` (the 2D evaluation has named them otherwise)."""
    from sim.kitti.eval3d import evaluate_folder_3d  # start-up: a 2D eval never loads it

    res = evaluate_folder_3d(tracks_dir, labels, split, missing=missing)
    if warn and res.missing:
        note(f"warning: {tracks_dir}: no tracks for sequence(s) {', '.join(res.missing)}: "
             f"{MISSING_RULES[missing]}")
    return res


def header_3d(res: Eval3DResult) -> dict[str, Any]:
    """The JSON's header fields when only the 3D evaluation ran (the 2D result has its own)."""
    return {"tracks": res.tracks, "labels": res.labels, "class": "Car",
            "similarity": "3D IoU", "split": sorted([*res.sequences, *(
                res.missing if res.missing_rule == "skip" else ())]),
            "missing": list(res.missing),
            "missing_scored_as": MISSING_RULES[res.missing_rule]}


def json_of(result: KittiResult | None, res3d: Eval3DResult | None) -> dict[str, Any]:
    """The object `robmot eval --json` prints: rates in percent, as the tables print them
    (AB3DMOT's MT/PT/ML are shares there); the 3D evaluation's under "3d"."""
    if result is not None:
        head = result.to_dict()
    elif res3d is not None:
        head = header_3d(res3d)
    else:
        raise ValueError("json_of: neither a 2D nor a 3D result")
    out: dict[str, Any] = for_output(head)
    if res3d is not None:
        from sim.kitti.eval3d import RATES as RATES_3D  # start-up: only with a 3D result

        out["3d"] = {k: v for k, v in for_output(res3d.to_dict(), RATES_3D).items()
                     if k != "units"}
    return out
