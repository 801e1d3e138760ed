"""Visualisation of a run: Rerun recordings (`RunRecorder`, `record_run`) and static BEV PNGs.

Rerun and matplotlib are imported inside the functions that need them, so importing
`sim.viz` costs nothing; `robmot run` without `--rerun` never loads either.
"""
from __future__ import annotations


def __getattr__(name):
    # lazy re-exports: `from sim.viz import RunRecorder` loads rerun only then
    if name in ("RunRecorder", "record_run", "log_run", "recording_id_for", "open_viewer",
                "has_display", "viewer_command"):
        from sim.viz import rerun_rec  # optional: the rerun extra, loaded on first use
        return getattr(rerun_rec, name)
    if name == "bev_png":
        from sim.viz.bev import bev_png  # start-up: loaded on first use (numpy)
        return bev_png
    if name in ("load_run", "load_run_frames"):
        from sim.viz import load  # start-up: loaded on first use (numpy, yaml)
        return getattr(load, name)
    raise AttributeError(f"module 'sim.viz' has no attribute {name!r}")


__all__ = ["RunRecorder", "record_run", "log_run", "recording_id_for", "open_viewer",
           "has_display", "viewer_command", "bev_png", "load_run", "load_run_frames"]
