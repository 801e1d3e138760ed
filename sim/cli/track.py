"""Track KITTI detection files with RobMOT.

Reads every DET_DIR/NNNN.txt (18-column tracking layout with track id -1 and a score, or the
17-column detection layout with no track id, as the real detector outputs are), tracks each
sequence with a fresh tracker, and writes OUT_DIR/NNNN.txt in the 18-column KITTI tracking
layout: frame id Car 0 0 alpha x1 y1 x2 y2 h w l x y z rotation_y score; the score column is
the track's certainty score f_t. Every input file is parsed and checked before anything is
written. OUT_DIR is built beside and swapped into place whole (a failure leaves it as it was);
an existing OUT_DIR is replaced only when an earlier `robmot track` wrote it (its
.robmot-tracks marker and nothing but NNNN.txt files), any other non-empty folder is refused.

What is written (input/output choices, beside the tracker's configuration):
  --box2d detection    the 2D box is the matched detection's own, from the input file
                       (-1 -1 -1 -1 when coasting)
  --box2d projected    the reported 3D box projected through P2 (8 corners, rounded, min/max,
                       clamped to 1242x375), as the authors' C++ writes it; needs --calib
                       with P2
  --output-rule all    every reported row
  --output-rule code   as the authors' C++: only rows whose LiDAR point has 0 < x < 120 and
                       |y| < 120 and whose projected 2D box touches the image (a corner
                       strictly inside 1242x375); needs --calib with P2
  --track-point        the point of each box the tracker tracks: its centre, or (bottom) the
                       centre of its bottom face, KITTI's location, as the authors' C++
                       tracks it (in bird's-eye view ~1 cm apart with a real calibration)
  --last-frame skip    no rows in a file's last frame (its max frame), as CasTrack's reader
                       never tracks a sequence's last frame
--tracker robmot-code implies --box2d projected --output-rule code --track-point bottom (it
reproduces the C++'s rows); every other variant --box2d detection --output-rule all
--track-point centre --last-frame write. Another tracker's factory may declare its own defaults
as `factory.writing = {field: value}` (castrack: last_frame "skip"). An explicit option
overrides either.

Coordinates: KITTI camera boxes (bottom centre) are moved to the LiDAR frame (box centre, or
the bottom face's centre with --track-point bottom) with
--calib DIR/NNNN.txt (R_rect · Tr_velo_cam) or, without it, the camera axes at the sensor
origin; --poses DIR/NNNN.txt gives each frame's LiDAR->world pose (3x4, 12 numbers a line,
optionally led by the frame number) so the tracker works in world coordinates.

Configuration, applied in this order: --preset (the paper's appendix table) or --config
FILE.yaml (a preset file, as `robmot tune` writes), --tracker variant, the switch flags, then
--set field=value for any TrackerConfig field.
Paper vs the authors' public C++ code, per switch:
  --no-dt              the paper adds D_t to S = H P H^T + R + D_t (default); off drops it
  --no-validity        the paper's certainty score and cache (default); off = the field's usual
                       baseline: score threshold + fixed max-age termination (CasTrack/AB3DMOT)
  --association        paper: hungarian (default); code: greedy nearest neighbour
  --validity-score     paper: s (default, s <= 0 floored at score_floor); code: max(s, 1)
  --output             paper/online: a track is reported from the frame it is confirmed
                       (default); code/retrospective: every frame of every ever-confirmed track
  --report-box         filtered state (default) or, as the code does, the matched detection box
  --report-coasting    also report confirmed tracks on frames they were not detected (the
                       code reports detected objects only, the default)

A KITTI file holds numbers within ±1e7 (sim.io.kitti). A coasting prediction can leave that
on legal input (a fast object far out keeps its velocity and acceleration): such a track ends
where its box first leaves the bounds — its rows from there on are not written, the rest are —
and the summary line says how many tracks ended so.
"""
from __future__ import annotations

import sys

from robmot.config import PRESETS, VARIANTS
from sim.base.errors import UserError
from sim.cli.eval import add_labels_option, print_table
from sim.cli.tracker_args import (  # noqa: F401  (build_config, build_tracker: re-exported)
    add_tracker_arguments,
    build_config,
    build_tracker,
)
from sim.kitti.track import (  # noqa: F401  (the library; re-exported for older imports)
    _KITTI_COLUMNS,
    _VARIANTS,
    CODE_WRITING,
    KittiFrame,
    Summary,
    Writing,
    _factory_writing,
    _maker,
    bounded_rows,
    build_writing,
    step_boxes,
    track_boxes,
    track_folder,
    write_rows,
    written_rows,
)


def add_arguments(p) -> None:
    p.add_argument("det_dir", metavar="DET_DIR", help="folder of KITTI detection files NNNN.txt "
                   "(or NNNN.txt.gz)")
    p.add_argument("out_dir", metavar="OUT_DIR", help="folder for the track files NNNN.txt "
                   "(created; must differ from DET_DIR)")
    p.add_argument("--preset", metavar="NAME",
                   help=f"detector preset (the paper's appendix table, and tuned ones): "
                   f"{', '.join(PRESETS)}")
    p.add_argument("--config", metavar="FILE", help="a preset file (YAML: preset + set, as "
                   "`robmot tune` writes) instead of --preset")
    p.add_argument("--calib", metavar="DIR", help="KITTI calib folder (calib/NNNN.txt with "
                   "R_rect and Tr_velo_cam, or R0_rect: / Tr_velo_to_cam:)")
    p.add_argument("--poses", metavar="DIR", help="pose folder (pose/NNNN.txt: per frame a 3x4 "
                   "LiDAR->world pose, 12 numbers, optionally led by the frame number)")

    add_tracker_arguments(p, default="robmot", tracker_help=(
        f"a RobMOT variant: {', '.join(VARIANTS)} (robmot: the paper, the default; robmot-code: "
        "all of the authors' code choices at once); a peer: castrack, ab3dmot; `nearest`; or "
        "your own tracker as package.module:factory (docs/trackers.md), stepped frame by frame "
        "with the detections' 2D boxes in frame.bbox2d"), set_help=(
        "a setting of your own tracker (a keyword argument of its factory; VALUE a YAML "
        "scalar), repeatable; for RobMOT's kind the same as --set"))
    p.add_argument("--no-dt", action="store_true",
                   help="drop D_t from S (paper: S = H P H^T + R + D_t)")
    p.add_argument("--no-validity", action="store_true",
                   help="replace the certainty score and cache by score threshold + max-age")
    p.add_argument("--association", choices=("hungarian", "greedy"),
                   help="paper: hungarian (default); authors' code: greedy nearest neighbour")
    p.add_argument("--validity-score", choices=("paper", "code"),
                   help="paper: s (default); authors' code: max(s, 1)")
    p.add_argument("--output", choices=("online", "retrospective"),
                   help="online (default): from the confirming frame on; retrospective "
                   "(authors' code): every frame of every ever-confirmed track")
    p.add_argument("--report-box", choices=("filtered", "detection"),
                   help="filtered state (default) or the matched detection box (authors' code)")
    p.add_argument("--report-coasting", action="store_true",
                   help="also report confirmed tracks on frames without their detection")
    p.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE",
                   help="override any TrackerConfig field, e.g. --set sigma=2.5 (repeatable)")
    p.add_argument("--box2d", choices=("detection", "projected"),
                   help="2D box written: the detection's own (default) or the reported 3D box "
                   "projected through P2 (authors' code; robmot-code's default; needs --calib)")
    p.add_argument("--output-rule", choices=("all", "code"),
                   help="all (default): every reported row; code (authors' code, robmot-code's "
                   "default; needs --calib): only rows with 0 < x < 120, |y| < 120 in the LiDAR "
                   "frame whose projected 2D box touches the 1242x375 image")
    p.add_argument("--track-point", choices=("centre", "bottom"),
                   help="box point tracked: its centre (default) or the centre of its bottom "
                   "face, KITTI's location (authors' code, robmot-code's default)")
    p.add_argument("--last-frame", choices=("write", "skip"),
                   help="write (default) or skip the rows of each file's last frame (CasTrack's "
                   "reader never tracks it: --tracker castrack's default)")
    p.add_argument("--eval", nargs="?", const="val", default=None, metavar="SPLIT",
                   help="after tracking, score OUT_DIR on the KITTI labels as `robmot eval` "
                        "does: split val (default), train-minus-val, training or 0001,0006")

    add_labels_option(p)


# ----------------------------------------------------------------------------------------
def run(args) -> int:
    config, plugin = build_tracker(args)
    writing = build_writing(args)
    evaluation = _prepare_eval(args)
    summary = track_folder(args.det_dir, args.out_dir, config, args.calib, args.poses, writing,
                           tracker=plugin if plugin is not None else
                           None if args.tracker in _VARIANTS() else (args.tracker, {}, {}))
    print(summary.line())
    _note_kernels()
    if evaluation is not None:
        # here: start-up of every command (loads numpy, scipy, numba, yaml)
        from sim.kitti.scores import evaluate

        print()
        print_table(evaluate(args.out_dir, args.labels, args.calib, args.eval), args.out_dir,
                    args.eval)
    return 0


def _prepare_eval(args):
    """Check --eval's split and labels before tracking (so a typo costs no tracking run)."""
    if args.eval is None:
        if args.labels is not None:
            raise UserError("--labels is only used with --eval")
        return None
    # here: start-up of every command (loads numpy, scipy, numba)
    from sim.kitti.scores import check_evaluation

    check_evaluation(args.labels, args.eval, args.calib)
    return args.eval


def _note_kernels() -> None:
    """Say so when the tracker ran on numba's JIT because the ahead-of-time module is stale."""
    from robmot import _kernels  # here: start-up of every command

    if _kernels.available():
        k = _kernels.kernels()
        if k.origin == "jit" and k.note:
            print(f"note: {k.note}, so numba's JIT ran the tracker (about 0.5 s more start-up); "
                  "`python -m robmot._aot` builds it", file=sys.stderr)
