"""Recordings of runs as files, as `robmot view` (sim/cli/view.py) and `robmot run --rerun`
(sim/cli/run.py) write them: the checks before a run is rebuilt (`check_view_outputs`), the
logger of a fresh run (`run_logger`), and the write itself (`write_recording`): written aside
and renamed into place when complete, so Ctrl-C leaves the old one whole; the run folder's own
recording (RUN_DIR/recording.rrd) is entered in the folder's list, so the next run into the
folder may replace it. Rerun itself is imported only by sim/viz/rerun_rec.py.
"""
from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

from sim.base.errors import UserError
from sim.io.files import atomic_path
from sim.io.outdir import RUN, check_distinct, check_output_file, check_replace_in, replace_in

RECORDING = "recording.rrd"       # the default recording, inside the run folder


def in_run_folder(rrd: Path | None, run_dir: Path | None) -> bool:
    """`rrd` is the run folder's own recording, RUN_DIR/recording.rrd."""
    return rrd is not None and run_dir is not None and \
        rrd.absolute().resolve() == (run_dir / RECORDING).absolute().resolve()


def check_view_outputs(run_dir: Path, rrd: Path | None, png: str | None,
                       out_named: bool) -> bool:
    """Before the run is rebuilt: the outputs writable (a run folder on a read-only mount is
    one line, not Rerun's error), not a file of the run (its config, tracks, ...), not each
    other, and the run folder's recording.rrd only when it is its own. `out_named`: the
    recording was named by --out. Whether the recording is the run folder's own."""
    for flag, value in (("--png", png),
                        ("--out" if out_named else "the recording (RUN_DIR/recording.rrd; --out "
                         "FILE.rrd writes it elsewhere)", rrd)):
        if value:
            check_output_file(value, flag)
    run_files = sorted(p for p in run_dir.rglob("*") if p.is_file() and p != run_dir / RECORDING
                       ) if run_dir.is_dir() else []
    check_distinct({"--png": png, "--out": rrd}, {"RUN_DIR": run_files})
    # the run folder's own recording (by default, or named): entered in the folder's list
    in_run = in_run_folder(rrd, run_dir)
    if in_run:
        check_replace_in(run_dir, RUN, RECORDING, "RUN_DIR")
    return in_run


def write_recording(run_dir: Path | None, rrd: Path, write: Callable[[Path], None],
                    flag: str) -> None:
    """write(path) writes the recording aside, renamed to `rrd` when complete; into the run
    folder `run_dir` (its recording.rrd) it is entered in the folder's list (`flag` names the
    folder in an error)."""
    if run_dir is not None and in_run_folder(rrd, run_dir):
        with replace_in(run_dir, RUN, RECORDING, flag) as tmp:
            write(tmp)
    else:
        with atomic_path(rrd) as tmp:
            write(tmp)


def run_logger() -> Callable[[Any, Path], None]:
    """log(result, rrd): a fresh run's recording (sim.viz.record_run), checked before anything
    runs (so a missing rerun extra fails fast)."""
    try:
        from sim.viz import record_run  # optional: the rerun extra
    except (ImportError, AttributeError):
        raise UserError("--rerun: recordings need the 'rerun' extra (rerun-sdk), which is not "
                        "installed: pip install -c constraints.txt -e '.[rerun]'") from None

    def log(result: Any, rrd: Path) -> None:
        import yaml  # optional: yaml (the testbed extra)

        s = result.scenario
        record_run(rrd, f"{s.name}-seed{s.seed}-{result.tracker_name}", result.truth,
                   result.sensor, result.tracks, occluders=result.occluders,
                   sensor_range=s.sensor.range_max, fov_deg=s.sensor.fov_deg,
                   config_text=yaml.safe_dump(result.config, sort_keys=False))
    return log
