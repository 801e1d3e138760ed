"""The `robmot` console command.

Each subcommand lives in its own module `sim.cli.<name>` exposing
``add_arguments(parser)`` and ``run(args) -> int``; heavy imports stay inside ``run``.
Errors meant for the user are raised as ``UserError`` and printed as one line.
"""
from __future__ import annotations

import argparse
import importlib
import os
import sys

from sim.errors import UserError

# name -> (module, one-line help)
SUBCOMMANDS = {
    "track": ("sim.cli.track", "track KITTI detection files with RobMOT"),
    "eval": ("sim.cli.eval", "score KITTI tracking results on the KITTI labels (TrackEval)"),
    "reproduce": ("sim.cli.reproduce", "the paper's KITTI validation tables on the real detections"),
    "calibrate": ("sim.cli.calibrate", "estimate a detector's D_t from truth and detections"),
    "fit-profile": ("sim.cli.fit_profile", "fit a detector profile from labels and detections"),
    "sim-to-real": ("sim.cli.sim_to_real", "the simulated detector against the real one on KITTI val"),
    "bench": ("sim.cli.bench", "measure tracker and end-to-end frames/s"),
    "run": ("sim.cli.run", "simulate a scenario, track it, score it into a run folder"),
    "study": ("sim.cli.study", "run a noise study (grid of runs) on a local pool or a Ray cluster"),
    "report": ("sim.cli.report", "write the Markdown + PNG report of a finished study"),
    "regress": ("sim.cli.regress", "run the regression suite against a committed baseline"),
    "view": ("sim.cli.view", "build (and open) a Rerun recording of a finished run"),
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="robmot",
        description="RobMOT 3D multi-object tracker and its simulation testbed.",
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_) in SUBCOMMANDS.items():
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as exc:  # a subcommand not built yet
            if exc.name != module:
                raise
            continue
        p = sub.add_parser(name, help=help_, description=(mod.__doc__ or help_).strip(),
                           formatter_class=argparse.RawDescriptionHelpFormatter)
        mod.add_arguments(p)
        p.set_defaults(_run=mod.run)
    return parser


def main(argv=None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "_run", None):
        parser.print_help()
        return 2
    try:
        return int(args._run(args) or 0)
    except UserError as exc:
        print(f"robmot {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:       # `robmot ... | head`: the reader left; not an error of ours
        # what is still buffered would fail again at exit: send it to /dev/null (Python docs)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0


if __name__ == "__main__":
    sys.exit(main())
