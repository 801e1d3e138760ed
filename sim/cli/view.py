"""Build a Rerun recording (and optionally a BEV picture) of a finished run.

  robmot view runs/po                          # writes runs/po/recording.rrd
  robmot view runs/po --out po.rrd --spawn     # and opens the Rerun viewer (needs a display)
  robmot view runs/po --frames 0,60,120 --png po.png   # static bird's-eye view of 3 frames

RUN_DIR is a folder written by `robmot run`. The run is re-simulated from its config.yaml
(same scenario and seed give the same frames; the truth comes from the cache), because the
KITTI files do not hold the tracker's inner state (covariances, certainty, unconfirmed tracks).
Without a display (no $DISPLAY / $WAYLAND_DISPLAY) --spawn only prints how to open the file.

Entity tree: world/truth, world/detections (coloured by origin), world/tracks/{confirmed,
coasting,unconfirmed,trails,covariance}, world/occluders, world/ego; time series
tracks/certainty/<id>, tracks/P/<id> (P_xx, P_yy), metrics/counts/...; timelines
`frame` and `sim_time`.
"""
from __future__ import annotations

import sys
from pathlib import Path

from sim.base.errors import UserError


def add_arguments(p) -> None:
    p.add_argument("run_dir", metavar="RUN_DIR", help="run folder written by `robmot run`")
    p.add_argument("--out", default=None, metavar="FILE.rrd",
                   help="recording to write (default: RUN_DIR/recording.rrd)")
    p.add_argument("--spawn", action="store_true",
                   help="open the Rerun viewer on the recording (where a display exists)")
    p.add_argument("--frames", default=None, metavar="I,J,...",
                   help="frames for the BEV picture (with --png), e.g. 0,50,100")
    p.add_argument("--png", default=None, metavar="FILE.png",
                   help="also write a static bird's-eye-view PNG of --frames")
    p.add_argument("--no-rrd", action="store_true", help="only the PNG, no recording")
    # here: when the parser is built (loads numpy, yaml)
    from sim.cli.tracker_args import add_tracker_arguments

    add_tracker_arguments(p, tracker_help=(
        "re-track the run's scenario and seed with this tracker instead of the run's own (a "
        "built-in name or your package.module:factory)"),
        set_help="a setting of that tracker (repeatable; VALUE a YAML scalar)")


def parse_frames(text: str | None, n_frames: int) -> list[int]:
    if text is None:   # three evenly spaced frames: start, middle, end
        return sorted({0, n_frames // 2, max(n_frames - 1, 0)})
    try:
        frames = [int(s) for s in text.split(",") if s.strip()]
    except ValueError:
        raise UserError(
            f"--frames: expected comma-separated frame numbers, got {text!r}"
        ) from None
    bad = [f for f in frames if not 0 <= f < n_frames]
    if not frames or bad:
        raise UserError(f"--frames: expected frame numbers in [0, {n_frames - 1}], got {text!r}")
    return frames


def run(args) -> int:
    # here: start-up of every command (loads numpy)
    from sim.viz.load import load_run, run_occluders

    run_dir = Path(args.run_dir)
    if args.no_rrd and not args.png:
        raise UserError("--no-rrd: nothing to do without --png FILE.png")
    if args.frames and not args.png:
        raise UserError("--frames: give --png FILE.png for the picture")
    # here: start-up of every command (loads numpy)
    from sim.viz.recording import RECORDING, check_view_outputs, write_recording

    rrd = None if args.no_rrd else Path(args.out) if args.out else run_dir / RECORDING
    check_view_outputs(run_dir, rrd, args.png, bool(args.out))
    # here: start-up of every command (loads numpy, yaml)
    from sim.cli.tracker_args import check_tracker, parse_tracker_set

    check_tracker(args.tracker)
    result = load_run(run_dir, tracker=args.tracker,
                      tracker_set=parse_tracker_set(args.tracker_set))
    occluders = run_occluders(result)
    if args.png:
        from sim.viz.bev import bev_png  # here: start-up of every command (loads numpy)

        frames = parse_frames(args.frames, len(result.truth))
        sc = result.scenario
        bev_png(args.png, frames, result.truth, result.sensor, result.tracks, occluders,
                sc.sensor.range_max, sc.sensor.fov_deg, title=f"{sc.name} seed {sc.seed}")
        print(f"wrote {args.png} (frames {', '.join(map(str, frames))})", file=sys.stderr)
    if args.no_rrd:
        return 0
    # here: start-up of every command (loads numpy, pyarrow, rerun)
    from sim.viz.rerun_rec import has_display, log_run, open_viewer, viewer_command

    out = rrd
    cfg = run_dir / "config.yaml"
    text = cfg.read_text(encoding="utf-8")
    write_recording(run_dir, out,
                    lambda tmp: log_run(result, tmp, occluders=occluders, config_text=text),
                    "RUN_DIR")
    print(f"wrote {out}", file=sys.stderr)
    how = " ".join(viewer_command(out))
    if args.spawn and open_viewer(out):
        print(f"opened the Rerun viewer ({how})", file=sys.stderr)
    elif args.spawn and not has_display():
        print(f"no display here ($DISPLAY / $WAYLAND_DISPLAY unset); open it on a machine with "
              f"one: `rerun {out.name}`, or drag it into https://app.rerun.io (rerun-sdk 0.41)",
              file=sys.stderr)
    else:
        print(f"open it with: {how}", file=sys.stderr)
    return 0
