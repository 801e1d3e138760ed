"""Run one scenario: truth → sensor → tracker → metrics, and write its run folder.

    from sim.run.scenario import load_scenario
    from sim.run.runner import run_scenario
    result = run_scenario(load_scenario("parked_drift"), out_dir="runs/pd", tracker="robmot")

Per frame: truth (from the truth cache) → SensorModel.observe → tracker.step(sensor_frame,
ego_pose); then tracker.finalize(history) and sim.metrics.evaluate. One root seed,
`np.random.SeedSequence(scenario.seed).spawn(3)`: [truth source, sensor + noise, tracker].

Run folder: its files and their writers are sim.run.folder (KITTI tracking layouts in
each frame's ego camera coordinates). The folder is built as a hidden sibling
`.DIR.tmp-<pid>-<random>` and renamed into place only
when complete, so an error leaves nothing half-written; an existing --out is replaced only
when it is a run folder (its `.robmot-run` marker and nothing but a run's files:
sim.io.outdir). Same scenario + seed ⇒ byte-identical files.
"""
from __future__ import annotations

import functools
import sys
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from robmot.types import Tracks
from sim.base.errors import UserError
from sim.base.frames import SensorFrame, TruthFrame
from sim.io.files import plain as _plain
from sim.io.outdir import RUN, check_target
from sim.run.folder import SEQUENCE, read_tracks, write_run, write_tracks
from sim.run.replay import replay_of
from sim.run.scenario import Scenario, load_scenario
from sim.run.sources import N_STREAMS, seed_streams, source_settings, truth_seed  # noqa: F401
from sim.trackers import Checked, entry, make_tracker, uses_robmot_config
from sim.trackers.protocol import REQUIRED, call_factory, check_settings
from sim.truth.cache import load_truth


@dataclass(frozen=True, eq=False)
class RunResult:
    scenario: Scenario
    tracker_name: str
    truth: list[TruthFrame]
    sensor: list[SensorFrame]
    tracks: list[Tracks]          # the tracker's final history (reported masks final)
    metrics: dict                 # sim.metrics.evaluate's: rates as fractions (in memory only;
    #                               metrics.json and the run line: percent, sim.metrics.units)
    out_dir: Path | None
    truth_cache_hit: bool
    occluders: list = field(default_factory=list)  # static BEV polygons the sensor used
    config: dict = field(default_factory=dict)     # what config.yaml holds
    timings: dict = field(default_factory=dict)    # seconds per stage
    provided: frozenset | None = None  # the Tracks fields the tracker filled (None: all)


# --------------------------------------------------------------------------------------------
# stages (the seeds and the truth source's settings: sim/run/sources.py)
# --------------------------------------------------------------------------------------------
def load_scenario_truth(scenario: Scenario, use_cache: bool = True):
    return load_truth(scenario.source_name, source_settings(scenario), where=scenario.where,
                      seed=truth_seed(scenario.seed), dt=scenario.dt, n_frames=scenario.n_frames,
                      use_cache=use_cache)


def all_occluders(scenario: Scenario, truth) -> list[np.ndarray]:
    return [o.polygon for o in scenario.occluders] + list(truth.occluders)


def make_sensor(scenario: Scenario, occluders: list[np.ndarray]):
    # imported here, not at the top: start-up (loads numba, scipy)
    from sim.sensor import SensorModel

    return SensorModel(scenario.sensor, scenario.noise, occluders=occluders,
                       seed=seed_streams(scenario.seed)[1])


def oracle_config(scenario: Scenario):
    """The scenario's tracker config with D_t set to the true jitter variances (σ at range 0:
    with a range-dependent σ the oracle gets its near-range value)."""
    # imported here, not at the top: start-up (loads numba, scipy)
    from sim.sensor.profiles import jitter_sigma

    sx, sy = jitter_sigma(scenario.noise, np.zeros(1))[0]
    return scenario.tracker_config.replace(dt_var_x=float(sx**2), dt_var_y=float(sy**2))


def make_run_tracker(scenario: Scenario, tracker=None, tracker_set: dict | None = None):
    """(name, tracker) for a run. `tracker`: None (the scenario's), a tracker name (registered
    or 'package.module:factory'), a factory (called with its settings: `tracker_set`, or the
    scenario's tracker.set when the scenario names no built-in), or an object with step.
    Anything but a built-in RobMOT-kind tracker is checked frame by frame
    (sim.trackers.protocol.Checked)."""
    context = {"dt": scenario.dt, "preset": scenario.tracker_preset}
    own_set = None if scenario.robmot_tracker else dict(scenario.tracker_set)
    if tracker is None:
        tracker = scenario.tracker_name
    if isinstance(tracker, str):
        if not uses_robmot_config(tracker):
            settings = dict(tracker_set if tracker_set is not None else
                            own_set if tracker == scenario.tracker_name and own_set else {})
            check_settings(tracker, _factory_of(tracker), settings, "tracker_set")
            return tracker, make_tracker(tracker, settings=settings, context=context)
        if tracker_set:
            raise UserError(f"tracker {tracker!r} takes RobMOT's settings: give them as the "
                            "scenario's tracker.set (TrackerConfig fields), not tracker_set")
        config = (oracle_config(scenario) if tracker in ("oracle", "oracle-cv")
                  else scenario.tracker_config)
        return tracker, make_tracker(tracker, config)
    if callable(getattr(tracker, "step", None)) and not isinstance(tracker, type):
        name = getattr(tracker, "name", None) or type(tracker).__name__
        return name, Checked(name, tracker)
    if callable(tracker):
        name = getattr(tracker, "name", None) or getattr(tracker, "__name__", None) or \
            type(tracker).__name__
        settings = dict(tracker_set if tracker_set is not None else own_set or {})
        check_settings(name, tracker, settings, "tracker_set")
        return name, Checked(name, call_factory(name, tracker, settings, context), settings)
    raise TypeError(f"run_scenario: tracker must be a tracker name, a factory or an object "
                    f"with step(frame, ego_pose); got {tracker!r}")


def _factory_of(name: str):
    return entry(name).factory


def _progress(iterable, total: int, enabled: bool, desc: str):
    if not enabled:
        return iterable
    from tqdm import tqdm  # optional: tqdm (the testbed extra)

    # disable=None: no bar when stderr is not a terminal (CI logs stay clean)
    return tqdm(iterable, total=total, desc=desc, file=sys.stderr, leave=False, unit="frame",
                disable=None)


def _metrics(truth, sensor, tracks, tracker_name: str, seed: int, provided=None,
             missing_why=None) -> dict:
    # imported here, not at the top: start-up (loads numba, scipy)
    from sim.metrics import evaluate

    return evaluate(truth, sensor, tracks, similarity="center", tracker_name=tracker_name,
                    seed=seed, provided=provided, missing_why=missing_why)


def tracker_provides(trk) -> frozenset | None:
    """The Tracks fields an in-process tracker fills, None = all: a checked plugin's required
    fields and the optional ones it declares or gave on every frame
    (sim.trackers.protocol.Checked.provides); else its `provides`."""
    # imported here, not at the top: start-up (loads numba, scipy)
    from sim.metrics.needs import check_provided

    if isinstance(trk, Checked):
        return frozenset(REQUIRED) | trk.provides
    provides = getattr(trk, "provides", None)
    try:
        return check_provided(provides)
    except ValueError as exc:
        raise UserError(f"tracker {getattr(trk, 'name', type(trk).__name__)!r}: `provides` "
                        f"{str(exc).split(': provided ', 1)[-1]}") from None


# --------------------------------------------------------------------------------------------
# the run
# --------------------------------------------------------------------------------------------
def run_scenario(scenario: Scenario, out_dir=None, tracker=None, *, use_cache: bool = True,
                 progress: bool = False, tracks_from=None,
                 tracker_set: dict | None = None) -> RunResult:
    """Simulate, track (or read tracks another tool wrote, `tracks_from`), score, and write
    the run folder when `out_dir` is given. `scenario` may also be a file path or a name.
    `tracker`: see make_run_tracker; `tracker_set`: a plugin tracker's settings (keyword
    arguments of its factory) when they are not the scenario's tracker.set."""
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    out_dir = Path(out_dir) if out_dir is not None else None
    if out_dir is not None:
        _check_out_dir(out_dir)
    timings: dict[str, float] = {}
    t0 = time.perf_counter()
    truth = load_scenario_truth(scenario, use_cache)
    timings["truth"] = time.perf_counter() - t0

    occluders = all_occluders(scenario, truth)
    sensor_model = make_sensor(scenario, occluders)
    if tracks_from is not None:
        if scenario.source_name == "kitti":
            raise UserError("--tracks-from: a KITTI replay's truth is the label file; score "
                            "another tool's tracks with `robmot eval DIR --split NNNN`")
        name, trk = "external", None
    else:
        name, trk = make_run_tracker(scenario, tracker, tracker_set)
    sensor_frames, history = [], []
    t_sensor = t_track = 0.0
    for tf in _progress(truth.frames, len(truth.frames), progress, scenario.name):
        t1 = time.perf_counter()
        sf = sensor_model.observe(tf)
        t2 = time.perf_counter()
        sensor_frames.append(sf)
        if trk is not None:
            history.append(trk.step(sf, tf.ego_pose))
        t_sensor += t2 - t1
        t_track += time.perf_counter() - t2
    t1 = time.perf_counter()
    if trk is not None:
        history = trk.finalize(history)
        provided, missing_why = tracker_provides(trk), None   # a plugin's: known after its steps
    else:
        history, provided, missing_why = read_external(
            tracks_from, truth.frames, [len(sf.detections) for sf in sensor_frames])
    timings["sensor"], timings["tracker"] = t_sensor, t_track + time.perf_counter() - t1

    t1 = time.perf_counter()
    replay = replay_of(scenario)          # a KITTI replay: scored by robmot eval too
    if replay is not None:                # a head start's boxes are no labels: not evaluated
        sensor_frames = [replay.labels_only(tf, sf) for tf, sf in
                         zip(truth.frames, sensor_frames, strict=True)]
    metrics = _metrics(truth.frames, sensor_frames, history, name, scenario.seed, provided,
                       missing_why)
    if replay is not None:
        metrics["kitti"] = score_replay(replay, truth.frames, sensor_frames, history)
    timings["metrics"] = time.perf_counter() - t1

    config = run_config(scenario, name, trk, truth)
    if out_dir is not None:
        t1 = time.perf_counter()
        write_run(out_dir, truth.frames, sensor_frames, history, metrics, config, replay,
                  provided=provided)
        timings["write"] = time.perf_counter() - t1
    timings["total"] = time.perf_counter() - t0
    return RunResult(scenario=scenario, tracker_name=name, truth=truth.frames,
                     sensor=sensor_frames, tracks=history, metrics=metrics, out_dir=out_dir,
                     truth_cache_hit=truth.cache_hit, occluders=occluders, config=config,
                     timings=timings, provided=provided)


def run_config(scenario: Scenario, tracker_name: str, tracker, truth) -> dict:
    cfg = getattr(tracker, "config", None)
    used = cfg.to_dict() if hasattr(cfg, "to_dict") else None
    own = getattr(tracker, "settings", None)      # a plugin's: its factory's keyword arguments
    return _plain({
        "scenario": scenario.to_dict(),
        "run": {"seed": scenario.seed, "tracker": tracker_name,
                "tracker_config": used,   # as the tracker ran it (variant / oracle changes)
                **({"tracker_settings": dict(own)} if own is not None else {}),
                "seed_streams": ["truth", "sensor+noise", "tracker"],
                "truth_seed": truth_seed(scenario.seed)},
        "truth": {"source": scenario.source_name, "source_version": truth.source_version,
                  "cache_key": truth.key, "resolved": truth.resolved_settings},
        "versions": versions(),
    })


def versions() -> dict:
    """The versions config.yaml records (read once a process: a study worker's runs each
    asked importlib.metadata again, 10-25 ms a run)."""
    return dict(_versions())


@functools.cache
def _versions() -> dict:
    from importlib import metadata  # start-up: loads importlib.metadata

    out = {"python": ".".join(map(str, sys.version_info[:3])), "numpy": np.__version__}
    for dist in ("robmot-testbed", "scipy", "trackeval"):
        try:
            out[dist] = metadata.version(dist)
        except metadata.PackageNotFoundError:
            out[dist] = None
    return out


# --------------------------------------------------------------------------------------------
# run folder
# --------------------------------------------------------------------------------------------
def _check_out_dir(out_dir: Path) -> None:
    """Refuse, before any work, a folder that is not a previous run (never delete a user's
    files): sim.io.outdir.RUN."""
    check_target(out_dir, RUN, "--out")


def score_replay(replay, truth, sensor, tracks) -> dict:
    """robmot eval of a replay's reported tracks (written to a temporary folder)."""
    poses = np.stack([f.ego_pose for f in truth])
    with tempfile.TemporaryDirectory(prefix="robmot-replay-") as tmp:
        write_tracks(Path(tmp) / f"{replay.sequence}.txt", tracks, poses, sensor, replay)
        return replay.evaluate(Path(tmp))


# --------------------------------------------------------------------------------------------
# tracks another tool wrote
# --------------------------------------------------------------------------------------------
def external_tracks_file(tracks_from) -> Path:
    p = Path(tracks_from)
    for cand in (p / "tracks" / f"{SEQUENCE}.txt", p / f"{SEQUENCE}.txt", p):
        if cand.is_file():
            return cand
    raise UserError(f"{p}: --tracks-from expected a file, or a folder with tracks/{SEQUENCE}.txt "
                    f"or {SEQUENCE}.txt")


def read_external(tracks_from, truth, n_detections=None) -> tuple[list[Tracks], frozenset, dict]:
    """(world-frame Tracks per frame, the Tracks fields the file provided, {missing field:
    why}) of `--tracks-from`: a run folder's tracks (the state layout, read exactly) or a plain
    KITTI tracking file (sim.run.folder.read_tracks)."""
    got = read_tracks(external_tracks_file(tracks_from), np.stack([f.ego_pose for f in truth]),
                      n_detections)
    return got.tracks, got.provided, got.missing_why


def read_external_tracks(tracks_from, truth) -> list[Tracks]:
    """Tracks files (KITTI layout, camera coords of each frame's ego) → world-frame
    robmot.Tracks; read_external also says which fields the file provided."""
    return read_external(tracks_from, truth)[0]


def summary_line(result: RunResult) -> str:
    """The `robmot run` line: HOTA and MOTA in percent (sim.metrics.units), counts, metres."""
    from sim.metrics.units import for_output, is_rate  # start-up: loads numpy, scipy, numba

    s = for_output(result.metrics).get("summary") or {}
    n_det = sum(len(f.detections) for f in result.sensor)
    n_false = sum(int(np.count_nonzero(f.truth_id < 0)) for f in result.sensor)
    n_trk = (
        len(np.unique(np.concatenate([t.ids[t.reported] for t in result.tracks])))
        if result.tracks
        else 0
    )

    gone = result.metrics.get("unavailable") or {}

    def fmt(k):
        v = s.get(k)
        if k in gone:
            from sim.metrics.needs import short_reason  # start-up: loads numpy, scipy, numba

            return f"{k} n/a ({short_reason(gone[k])})"
        if k == "drift_mean_m":       # drift is conditional on a live track: with its coverage
            cov = s.get("drift_coverage")
            if v is None:
                why = "no hidden frames" if cov is None else f"coverage {cov:.1f} %"
                return f"{k} n/a ({why})"
            return f"{k} {v:.3f} (coverage {cov:.1f} %)"
        if v is None:
            return f"{k} n/a (undefined)"
        if is_rate(k):
            return f"{k} {v:.2f} %"
        return f"{k} {v:.3f}" if isinstance(v, float) else f"{k} {v}"

    scores = ", ".join(fmt(k) for k in ("HOTA", "MOTA", "IDSW", "drift_mean_m",
                                         "ghost_tracks_confirmed") if k in s) or "no metrics"
    where = f" -> {result.out_dir}" if result.out_dir is not None else ""
    return (f"{result.scenario.name} seed {result.scenario.seed} [{result.tracker_name}]: "
            f"{len(result.truth)} frames, {n_det} detections ({n_false} false), {n_trk} tracks "
            f"reported; {scores}; {result.timings.get('total', 0.0):.2f} s{where}")
