"""Measure RobMOT's frames/s: tracker only, `robmot track` end to end, and a filterpy baseline.

Workloads: (a) a seeded synthetic KITTI-like dense load, 15 cars driving + 40 low-score
(0-0.3) boxes a frame, 5,000 frames (500 with --quick); (b) the real CasA detections
(default data/kitti/detections/casa, vendored in the repository). Figures are medians over
--repeats. "tracker" times Tracker.step on detections
already in arrays (the paper's 3,221 FPS figure is of this kind, file I/O excluded);
"end-to-end" parses every file, tracks and writes every result in process; "process" is one
whole `robmot track` subprocess. The ratio compares the tracker with a plain per-track
filterpy implementation (benchmarks/filterpy_baseline.py) timed in the same process on the
same detections. Prints the machine it ran on. The code lives in benchmarks/bench_tracker.py.
"""
from __future__ import annotations

import importlib.util
from pathlib import Path

from sim.base.errors import UserError
from sim.base.paths import BENCH_DIR, REPO_ROOT

_BENCH = BENCH_DIR / "bench_tracker.py"


def _module():
    if not _BENCH.is_file():
        raise UserError(
            f"{_BENCH.name}: benchmarks/ folder not found (run from a source checkout)"
        )
    spec = importlib.util.spec_from_file_location("robmot_bench_tracker", _BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def add_arguments(p) -> None:
    p.add_argument("--quick", action="store_true",
                   help="500 dense frames, 1 repeat, 200 filterpy frames (a smoke run)")
    p.add_argument("--casa", metavar="DIR", help="real CasA detections (default "
                   "data/kitti/detections/casa)")
    p.add_argument("--frames", type=int, metavar="N", help="dense synthetic frames (default 5000)")
    p.add_argument("--repeats", type=int, metavar="R", help="repeats per figure (default 3)")
    p.add_argument("--baseline-frames", type=int, metavar="N",
                   help="frames the filterpy baseline is timed on (default 1000)")
    p.add_argument("--preset", default=None, help="tracker preset (default casa; with --tracker "
                   "its per-detector preset, default: the detections folder's name when it is "
                   "one of the vendored detectors)")
    p.add_argument("--config", metavar="FILE", default=None,
                   help="time the configuration of a preset file (robmot tune's) instead")
    # here: when the parser is built (loads numpy, yaml)
    from sim.cli.tracker_args import add_tracker_arguments

    add_tracker_arguments(p, tracker_help=(
        "time another tracker (a built-in such as nearest, or your own package.module:factory) "
        "on KITTI detections: tracker.step alone and robmot track in process, medians of "
        "--repeats (benchmarks/bench_any_tracker.py); --preset is passed as its preset"),
        set_help="a setting of that tracker (repeatable)")
    p.add_argument("--detections", metavar="DIR", default=None,
                   help="with --tracker: the detections (default data/kitti/detections/casa)")
    p.add_argument("--split", default="val", metavar="SPLIT",
                   help="with --tracker: the sequences timed (default val)")
    p.add_argument("--write-dense", metavar="DIR",
                   help="only write the dense load as KITTI detections DIR/0000.txt (--frames "
                   "frames, default 5000) and exit: to time `robmot track DIR OUT --preset casa`")


def run(args) -> int:
    for name in ("frames", "repeats", "baseline_frames"):
        v = getattr(args, name)
        if v is not None and v < 1:
            raise UserError(f"--{name.replace('_', '-')}: expected a whole number >= 1, got {v}")
    from robmot.config import PRESETS, VARIANTS  # here: start-up of every command (loads numpy)

    if args.tracker is not None and args.tracker not in VARIANTS:
        return _run_other(args)
    if args.tracker_set or args.detections:
        raise UserError("--tracker-set, --detections: for another tracker (--tracker NAME); "
                        "RobMOT's own benchmark is `robmot bench` with --preset/--config")
    if args.tracker not in (None, "robmot"):
        raise UserError(f"--tracker {args.tracker}: RobMOT's variants are timed through "
                        "--preset/--config (robmot bench times the paper's tracker)")
    args.preset = args.preset or "casa"

    if args.preset not in PRESETS:
        raise UserError(f"unknown preset {args.preset!r}; known: {', '.join(PRESETS)}")
    if args.casa and not Path(args.casa).is_dir():
        raise UserError(f"{args.casa}: CasA folder not found")
    if args.write_dense:
        folder = Path(args.write_dense)
        if folder.exists() and not folder.is_dir():
            raise UserError(f"{folder}: exists and is not a folder")
        _module().write_dense_folder(folder, args.frames or 5000)
        print(f"wrote {folder / '0000.txt'}: {args.frames or 5000} frames of the dense load")
        return 0
    if args.config is not None:
        # here: start-up of every command (loads numpy, yaml)
        from sim.trackers.preset_file import read_preset_file

        read_preset_file(args.config)          # a bad file is one line before any timing
    _module().run_bench(args.quick, args.casa, args.frames, args.repeats, args.baseline_frames,
                        args.preset, config_file=args.config)
    return 0


def _run_other(args) -> int:
    # here: start-up of every command (loads numpy, yaml)
    from sim.cli.tracker_args import check_tracker, parse_tracker_set

    check_tracker(args.tracker)
    settings = parse_tracker_set(args.tracker_set)
    det = Path(args.detections) if args.detections else REPO_ROOT / "data/kitti/detections/casa"
    if not det.is_dir():
        raise UserError(f"{det}: detections folder not found")
    spec = importlib.util.spec_from_file_location(
        "robmot_bench_any", _BENCH.with_name("bench_any_tracker.py"))
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    preset = args.preset or (det.name if det.name in ("casa", "pointrcnn", "pvrcnn", "second")
                             else None)
    mod.run(args.tracker, settings, preset, det, REPO_ROOT / "data/kitti/calib", args.split,
            args.repeats or 3)
    return 0
