"""The `robmot` console command.

Each subcommand lives in its own module `sim.cli.<name>` exposing
``add_arguments(parser)`` and ``run(args) -> int``; heavy imports stay inside ``run``.
Errors meant for the user are raised as ``UserError`` and printed as one line, exit code 2;
so is an OSError of the environment (read-only, disk full, permission denied). Ctrl-C exits
130 and SIGTERM 143, each after the same clean stop (workers ended, temp folders removed).
"""
from __future__ import annotations

import argparse
import importlib
import os
import signal
import sys
import threading

from sim.base.errors import Terminated, UserError
from sim.base.paths import CACHE_HELP

# name -> (module, one-line help)
SUBCOMMANDS = {
    "track": ("sim.cli.track", "track KITTI detection files with RobMOT"),
    "eval": ("sim.cli.eval", "score KITTI tracking results on the KITTI labels (TrackEval)"),
    "reproduce": (
        "sim.cli.reproduce",
        "the paper's KITTI validation tables on the real detections",
    ),
    "calibrate": ("sim.cli.calibrate", "estimate a detector's D_t from truth and detections"),
    "tune": ("sim.cli.tune", "fit a tracker's thresholds to a detector (Optuna, scored by eval)"),
    "tune-online": (
        "sim.cli.tune_online",
        "tune online presets for the four KITTI detectors; reports/online_tuning",
    ),
    "fit-profile": ("sim.cli.fit_profile", "fit a detector profile from labels and detections"),
    "sim-to-real": (
        "sim.cli.sim_to_real",
        "the simulated detector against the real one on KITTI val",
    ),
    "bench": ("sim.cli.bench", "measure tracker and end-to-end frames/s"),
    "run": ("sim.cli.run", "simulate a scenario, track it, score it into a run folder"),
    "study": (
        "sim.cli.study",
        "run a noise study (grid of runs) on a local pool or a Ray cluster",
    ),
    "report": ("sim.cli.report", "write the Markdown + PNG report of a finished study"),
    "regress": ("sim.cli.regress", "run the regression suite against a committed baseline"),
    "view": ("sim.cli.view", "build (and open) a Rerun recording of a finished run"),
}

# the commands that simulate truth, so read and fill the truth cache (sim.base.paths.cache_root)
CACHING = ("run", "study", "regress", "view", "tune", "tune-online", "sim-to-real", "reproduce")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="robmot",
        description="RobMOT 3D multi-object tracker and its simulation testbed.",
        epilog=CACHE_HELP,
    )
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name, (module, help_) in SUBCOMMANDS.items():
        mod = importlib.import_module(module)
        p = sub.add_parser(name, help=help_, description=(mod.__doc__ or help_).strip(),
                           epilog=CACHE_HELP if name in CACHING else None,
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
    previous = _raise_on_sigterm()
    try:
        return int(args._run(args) or 0)
    except UserError as exc:
        print(f"robmot {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except ModuleNotFoundError as exc:   # a lean install: an extra this command needs is absent
        extra = _extra_of(exc.name)
        if extra is None:
            raise
        print(
            f"robmot {args.command}: error: this command needs the Python package "
            f"{(exc.name or '').partition('.')[0]!r} of the {extra!r} extra, which is not "
            "installed: "
            f"pip install -c constraints.txt -e '.[{extra}]' (`make setup` installs every "
            "extra)",
            file=sys.stderr,
        )
        return 2
    except BrokenPipeError:       # `robmot ... | head`: the reader left; not an error of ours
        # what is still buffered would fail again at exit: send it to /dev/null (Python docs)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 0
    except OSError as exc:     # the environment: read-only, disk full, permissions, ...
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"robmot {args.command}: error: {where}{exc.strerror or exc}", file=sys.stderr)
        return 2
    except Terminated:
        print("terminated", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


# top-level modules of the optional extras (pyproject.toml) -> the extra that installs them
EXTRA_MODULES = {
    **dict.fromkeys(("yaml", "tqdm", "matplotlib", "pyarrow", "trackeval", "libsumo", "sumolib",
                     "traci", "sumo", "highway_env", "gymnasium", "optuna"), "testbed"),
    "ray": "ray",
    "rerun": "rerun",
}


def _extra_of(module: str | None) -> str | None:
    """The extra that installs `module` (a dotted name counts by its top level), or None."""
    return EXTRA_MODULES.get((module or "").partition(".")[0])


def _raise_on_sigterm():
    """SIGTERM raises Terminated (a KeyboardInterrupt) in the main thread: a study ends its
    workers and a write removes its temporary folder, as on Ctrl-C. The previous handler,
    or None when not in the main thread."""
    if threading.current_thread() is not threading.main_thread():
        return None

    def handler(signum, frame):
        raise Terminated()

    return signal.signal(signal.SIGTERM, handler)


if __name__ == "__main__":
    sys.exit(main())
