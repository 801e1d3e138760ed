"""Score KITTI tracking results on the KITTI labels: the official KITTI tracking evaluation.

  robmot eval out/casa-val                      # the vendored labels, split val
  robmot eval out/casa --split train-minus-val --json
  robmot eval my_tracks --labels KITTI/training/label_02 --calib KITTI/training/calib

TRACKS_DIR holds one KITTI tracking results file per sequence, NNNN.txt or NNNN.txt.gz
(frame id type truncated occluded alpha x1 y1 x2 y2 h w l x y z rotation_y [score]), as
`robmot track` and every KITTI tracker write. The evaluation is TrackEval's Kitti2DBox for
class Car, called as TrackEval's own evaluator does: 2D-box IoU, Van boxes and boxes occluded
> 2 or truncated as distractors, DontCare regions and boxes under 25 px removed; HOTA, DetA,
AssA, LocA (HOTA family, averaged over its 19 thresholds), MOTA, MOTP, IDSW, Frag, MT/PT/ML
(CLEAR at IoU 0.5), IDF1, per sequence and combined (counts summed first).

Splits: val = 0001 0006 0008 0010 0012 0013 0014 0015 0016 0018 0019 (CasTrack's, AB3DMOT's and
the RobMOT paper's "validation"); train-minus-val = the other ten; training = all 21; or a list
such as 0001,0006. A split sequence with no file in TRACKS_DIR is not scored (default; the
scores are over the sequences present, as the paper's tables score CasA, which has no 0019) or,
with --missing empty, scored as empty (all misses, the official evaluation's rule); either way
the table's header, the JSON ("missing", "missing_scored_as") and a warning name it. Files of
other sequences are not scored.

Also the testbed's own measures on labelled data: MOTA, HOTA and IDSW per range bin (0-30,
30-50, 50+ m of BEV distance to the LiDAR, through the calibration), the confirmation latency
(frames from a label track's first evaluated frame to the first frame a reported box matches
it) and the share of label gaps of >= 10 frames after which the track id is the same.

3D evaluation (--similarity 3d, or both for the 2D and the 3D one): AB3DMOT's KITTI 3D MOT
metrics, its scripts/KITTI/evaluate.py reimplemented (reproduces its figures to 0.01): boxes
matched by 3D IoU (KITTI camera boxes: rotated bird's-eye footprint intersection x height
overlap), at IoU 0.25, 0.5 and 0.7. Per threshold: sAMOTA, AMOTA, AMOTP (averaged over 40 recall
points, sweeping a threshold on each track's mean score, column 18), and MOTA, MOTP, IDSW,
Frag, FP, FN at the score threshold with the best MOTA, as AB3DMOT prints them; AB3DMOT's rules
(Car and Van rows; Van, occluded > 2 and truncated label boxes ignored; unmatched track boxes
<= 25 px tall or > 50 % in a DontCare region ignored). Also HOTA on 3D IoU: TrackEval's HOTA
(DetA, AssA, LocA) on Kitti2DBox's preprocessing with the 3D IoU, averaged over alpha 0.05-0.95,
and HOTA at alpha 0.25, 0.5, 0.7. Combined over the sequences only. Every scored row needs a 3D
box (h w l > 0, x y z, rotation_y): a file without (2D trackers, the authors' C++ output) is
one line naming file and line. Details and each convention: docs/kitti.md.

--json prints one object: {"combined": {...}, "sequences": {"0001": {...}, ...}, ...,
"units": {"rates": "percent"}}, rates (HOTA, MOTA, IDF1, sAMOTA, ...) in percent as in the
table, counts as counts; with --similarity 3d or both, "3d": {"thresholds": {"0.25": {"sAMOTA",
"AMOTA", "AMOTP", "MOTA", "MOTP", "IDSW", ...}, "0.5": ..., "0.7": ...}, "HOTA", "DetA",
"AssA", "LocA", "HOTA(0.25)", ...} (3d alone: no 2D keys). Bad input (missing columns, a
sequence with no labels, frames past a sequence's end, repeated ids in a frame, an empty
folder, no 3D box for the 3D evaluation) is one line naming file and line, exit 2.
"""
from __future__ import annotations

import json


def add_arguments(p) -> None:
    p.add_argument("tracks_dir", metavar="TRACKS_DIR",
                   help="folder of KITTI tracking results NNNN.txt (or .txt.gz)")
    add_labels_option(p)
    p.add_argument("--calib", metavar="DIR", default=None,
                   help="calibration of the labelled sequences (calib/NNNN.txt), for the range "
                        "bins' distances; default: data/kitti/calib")
    p.add_argument("--split", default="val", metavar="SPLIT",
                   help="val (default), train-minus-val, training, or a list 0001,0006")
    p.add_argument("--json", action="store_true",
                   help="print one JSON object (combined and per sequence) instead of the table")
    p.add_argument("--no-by-range", action="store_true",
                   help="skip the range bins (about 4x faster)")
    p.add_argument("--similarity", choices=("2d", "3d", "both"), default="2d",
                   help="2d (default): TrackEval Kitti2DBox on 2D box IoU; 3d: AB3DMOT's 3D MOT "
                        "evaluation on 3D IoU at 0.25/0.5/0.7 (sAMOTA, AMOTA, AMOTP, MOTA, ...) "
                        "and HOTA on 3D IoU; both: the two")
    p.add_argument("--missing", choices=("skip", "empty"), default="skip",
                   help="a split sequence with no tracks file: skip = not scored (default), "
                        "empty = scored as all misses")


def add_labels_option(p) -> None:
    """--labels, shared with `robmot track --eval`."""
    p.add_argument("--labels", metavar="DIR", default=None,
                   help="KITTI label folder (label_02/NNNN.txt[.gz]); default: the KITTI "
                        "tracking training labels vendored in data/kitti/label_02")


def run(args) -> int:
    # here: start-up of every command (loads numpy, scipy, numba, yaml)
    from sim.kitti.scores import evaluate, evaluate_3d, json_of

    sim = getattr(args, "similarity", "2d")
    result = res3d = None
    if sim != "3d":
        result = evaluate(args.tracks_dir, args.labels, args.calib, args.split,
                          by_range=not args.no_by_range, missing=args.missing)
    if sim != "2d":
        res3d = evaluate_3d(args.tracks_dir, args.labels, args.split, args.missing,
                            warn=result is None)
    if args.json:
        print(json.dumps(json_of(result, res3d), indent=2, allow_nan=False))
        return 0
    if result is not None:
        print_table(result, args.tracks_dir, args.split)
    if res3d is not None:
        if result is not None:
            print("")
        print_table_3d(res3d, args.tracks_dir, args.split)
    return 0


def print_table_3d(res, tracks_dir, split) -> None:
    print(f"KITTI 3D MOT evaluation, Car (AB3DMOT's, 3D IoU): {tracks_dir}, "
          f"{len(res.sequences)} sequences of split {split}, combined")
    if res.missing:
        print(f"no tracks file for {', '.join(res.missing)}: "
              + ("not scored" if res.missing_rule == "skip" else "scored as empty (all misses)"))
    print(res.table())


def print_table(result, tracks_dir, split) -> None:
    # here: start-up of every command (loads numpy, scipy, numba, yaml)
    from sim.kitti.evaluate import MISSING_RULES

    n = len(result.sequences) + (len(result.missing) if result.missing_rule == "skip" else 0)
    print(f"KITTI tracking evaluation, Car (TrackEval Kitti2DBox): {tracks_dir}, "
          f"{len(result.sequences)} of {n} sequences of split {split}" if result.missing and
          result.missing_rule == "skip" else
          f"KITTI tracking evaluation, Car (TrackEval Kitti2DBox): {tracks_dir}, "
          f"{len(result.sequences)} sequences of split {split}")
    if result.missing:
        other = ("--missing empty scores them as all misses" if result.missing_rule == "skip"
                 else "the default, --missing skip, leaves them out")
        print(f"no tracks file for {', '.join(result.missing)}: "
              f"{MISSING_RULES[result.missing_rule]} ({other})")
    print(result.table())
