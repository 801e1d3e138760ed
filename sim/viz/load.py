"""A finished run folder back as frames, for `robmot view`.

The run folder's files keep what the metrics need (sim.run.folder: every live track row with
its state), not all of the tracker's inner state (P, velocity). So a run is re-simulated from
its `config.yaml` (resolved scenario, seed, tracker) with `sim.run.runner.run_scenario`: same
scenario and seed give byte-identical outputs, and the truth comes from the truth cache. The
re-simulated tracks are checked against the folder's tracks file: its reported rows (every row
but the DontCare ones, which are live tracks not reported that frame).
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from sim.base.errors import UserError

# keys of Scenario.to_dict() that are derived, not scenario-file fields
_DERIVED_TOP = ("n_frames",)
_DERIVED_TRACKER = ("config",)


def load_run(run_dir, tracker=None, tracker_set=None):
    """Re-run a run folder's resolved configuration; returns the sim.run.runner.RunResult.
    `tracker` (and its `tracker_set`): re-track the run's scenario and seed with another
    tracker instead of the run's own (`robmot view --tracker`)."""
    import yaml  # optional: yaml (the testbed extra)

    # imported here, not at the top: start-up (loads yaml)
    from sim.run.runner import run_scenario
    from sim.run.scenario import scenario_from_dict

    run_dir = Path(run_dir)
    cfg_path = run_dir / "config.yaml"
    if not cfg_path.is_file():
        raise UserError(f"{run_dir}: not a run folder (no config.yaml); "
                        "make one with `robmot run SCENARIO --out DIR`")
    from sim.io.files import safe_load  # start-up: loads numpy

    try:
        config = safe_load(cfg_path.read_text(encoding="utf-8"))
        data = dict(config["scenario"])
        run_tracker = (config.get("run") or {}).get("tracker")
        run_set = (config.get("run") or {}).get("tracker_settings")
    except (OSError, UnicodeDecodeError, yaml.YAMLError, KeyError, TypeError,
            AttributeError) as exc:
        raise UserError(f"{cfg_path}: expected a run config with a 'scenario' mapping "
                        f"({type(exc).__name__}: {exc})") from None
    for k in _DERIVED_TOP:
        data.pop(k, None)
    if isinstance(data.get("tracker"), dict):
        data["tracker"] = {k: v for k, v in data["tracker"].items() if k not in _DERIVED_TRACKER}
    scenario = scenario_from_dict(data, where=str(cfg_path))
    if tracker is not None or tracker_set:      # another tracker on the run's scenario and seed
        from sim.trackers import uses_robmot_config  # start-up: loads numpy

        other = tracker if tracker is not None else run_tracker
        if other == "external":
            raise UserError(f"{run_dir}: a run of another tool's tracks (--tracks-from); "
                            "--tracker-set needs --tracker NAME")
        if uses_robmot_config(other):
            if run_tracker != "external" and not uses_robmot_config(run_tracker):
                data["tracker"] = {**data.get("tracker", {}), "set": {}}   # a plugin's own
            sets = [f"tracker.set.{k}={v}" for k, v in (tracker_set or {}).items()]
            scenario = scenario_from_dict(data, where=str(cfg_path),
                                          overrides=[f"tracker.name={other}", *sets])
            return run_scenario(scenario, out_dir=None)
        return run_scenario(scenario, out_dir=None, tracker=other,
                            tracker_set=dict(tracker_set or {}))
    external = run_tracker == "external"
    result = run_scenario(scenario, out_dir=None, tracker=None if external else run_tracker,
                          tracks_from=run_dir if external else None,
                          tracker_set=None if external else run_set)
    _check_same(run_dir, result)
    return result


def load_run_frames(run_dir):
    """(truth, sensor, tracks, occluders, scenario) of a run folder, re-simulated."""
    result = load_run(run_dir)
    return result.truth, result.sensor, result.tracks, run_occluders(result), result.scenario


def run_occluders(result) -> list[np.ndarray]:
    """The scenario's occluders plus the truth source's own (e.g. SUMO buildings)."""
    occ = getattr(result, "occluders", None)
    if occ is not None:
        return [np.asarray(o) for o in occ]
    from sim.run.runner import all_occluders, load_scenario_truth  # start-up: loads numpy, yaml

    return all_occluders(result.scenario, load_scenario_truth(result.scenario, use_cache=True))


def _check_same(run_dir: Path, result) -> None:
    """The re-simulation must reproduce the folder's reported tracks (else code or cache
    changed)."""
    files = sorted((run_dir / "tracks").glob("*.txt"))   # 0000.txt, or a replay's NNNN.txt
    if not files:
        return
    path = files[0]
    rows = [ln.split() for ln in path.read_text().splitlines()
            if ln.strip() and not ln.startswith("#")]
    lines = sum(1 for r in rows if len(r) < 3 or r[2] != "DontCare")   # a reported row
    reported = sum(int(t.reported.sum()) for t in result.tracks)
    if lines != reported:
        raise UserError(
            f"{path}: re-simulating {run_dir}/config.yaml gives {reported} reported "
            f"track boxes, the folder has {lines}; the code or the truth cache changed "
            f"since the run. Re-run it with `robmot run`, or record while running "
            f"with `robmot run ... --rerun FILE.rrd`"
        )
