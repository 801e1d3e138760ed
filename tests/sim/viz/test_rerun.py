"""Rerun recordings: entity tree, timelines, deterministic ids, box counts — read back from
.rrd."""

from __future__ import annotations

import numpy as np
import pytest

rr = pytest.importorskip("rerun")

from robmot.tracker import Tracker  # noqa: E402
from robmot.types import Detections  # noqa: E402
from sim.base.frames import ORIGIN_GHOST, SensorFrame, TruthFrame  # noqa: E402

N_FRAMES = 30
WALL = np.array([[5.0, 8.0], [15.0, 8.0], [15.0, 10.0], [5.0, 10.0]])


def synthetic_run(n_frames=N_FRAMES, seed=0):
    """6 vehicles on straight lines, a moving ego, one ghost per frame; tracked by the real
    Tracker.
    Vehicle 3 is hidden (not evaluable, undetected) in frames 10-19."""
    rng = np.random.default_rng(np.random.SeedSequence(seed))
    n = 6
    start = np.c_[np.linspace(-20, 20, n), np.linspace(-12, 12, n)]
    vel = np.c_[np.full(n, 3.0), np.zeros(n)]
    lwh = np.tile([4.5, 1.9, 1.6], (n, 1))
    truth, sensor, tracks = [], [], []
    tracker = Tracker()
    for f in range(n_frames):
        t = 0.1 * f
        pose = np.eye(4)
        pose[:3, 3] = [2.0 * t, 0.0, 1.73]
        xyz = np.c_[start + vel * t, np.full(n, 0.8)]
        tf = TruthFrame(frame=f, t=t, ids=np.arange(n, dtype=np.int64), xyz=xyz, lwh=lwh,
                        yaw=np.zeros(n), velocity=vel, kind=np.zeros(n, np.int8), ego_pose=pose)
        evaluable = np.ones(n, bool)
        if 10 <= f < 20:
            evaluable[3] = False
        seen = np.flatnonzero(evaluable)
        ghost = np.array([[30.0 * rng.random() - 15, 25.0, 0.8]])
        w = np.vstack(
            [xyz[seen] + np.c_[rng.normal(0, 0.1, (seen.size, 2)), np.zeros(seen.size)], ghost]
        )
        lidar = w - pose[:3, 3]                     # ego does not rotate
        m = w.shape[0]
        dets = Detections(lidar, np.vstack([lwh[seen], [[4.0, 1.8, 1.5]]]), np.zeros(m),
                          np.r_[np.full(seen.size, 5.0), 0.5])
        origin = np.r_[np.zeros(seen.size), ORIGIN_GHOST].astype(np.int8)
        sf = SensorFrame(detections=dets, truth_id=np.r_[seen, -1].astype(np.int64), origin=origin,
                         ghost_id=np.r_[np.full(seen.size, -1), f].astype(np.int64),
                         visible=evaluable.astype(float), evaluable=evaluable)
        truth.append(tf)
        sensor.append(sf)
        tracks.append(tracker.step(dets, ego_pose=pose))
    return truth, sensor, tracks


@pytest.fixture(scope="module")
def run():
    return synthetic_run()


@pytest.fixture(scope="module")
def rrd(run, tmp_path_factory):
    from sim.viz import record_run

    path = tmp_path_factory.mktemp("rrd") / "run.rrd"
    truth, sensor, tracks = run
    metrics = [
        {"ospa": float(i), "nested": {"n": i}, "note": "skip me"} for i in range(len(truth))
    ]
    record_run(path, "synthetic-seed0", truth, sensor, tracks, occluders=[WALL],
               sensor_range=60.0, fov_deg=120.0, config_text="seed: 0\nname: synthetic\n",
               metrics=metrics)
    return path


def chunks(path):
    return list(rr.chunk.RrdReader(path).stream())


def rows_at(path, entity, column):
    """{frame: value of `column`} over the temporal chunks of one entity."""
    out = {}
    for c in chunks(path):
        if c.entity_path == entity and not c.is_static:
            rb = c.to_record_batch()
            for f, v in zip(
                rb.column("frame").to_pylist(), rb.column(column).to_pylist(), strict=False
            ):
                out[f] = v
    return out


def test_entity_tree(rrd):
    paths = {c.entity_path for c in chunks(rrd)}
    for p in ("/world/truth", "/world/detections", "/world/tracks/confirmed",
              "/world/tracks/unconfirmed", "/world/tracks/trails", "/world/tracks/covariance",
              "/world/occluders/walls", "/world/occluders/outline", "/world/ego", "/world/ego/box",
              "/world/ego/range", "/world/ego/fov", "/config", "/metrics/counts/tracks/confirmed",
              "/metrics/counts/detections/ghost", "/metrics/run/ospa", "/metrics/run/nested/n"):
        assert p in paths, p
    assert "/metrics/run/note" not in paths          # non-numeric metrics are not plotted
    assert any(p.startswith("/tracks/certainty/") for p in paths)
    assert any(p.startswith("/tracks/P/") for p in paths)


def test_frame_timeline_and_sim_time(rrd):
    frames = rows_at(rrd, "/world/truth", "Boxes3D:centers")
    assert sorted(frames) == list(range(N_FRAMES))
    for c in chunks(rrd):
        if c.entity_path == "/world/truth" and not c.is_static:
            assert set(c.timeline_names) == {"frame", "sim_time"}


def test_box_counts_match_truth_and_detections(run, rrd):
    truth, sensor, tracks = run
    centers = rows_at(rrd, "/world/truth", "Boxes3D:centers")
    labels = rows_at(rrd, "/world/truth", "Boxes3D:labels")
    for f in (0, 12, N_FRAMES - 1):
        assert len(centers[f]) == len(truth[f])
    np.testing.assert_allclose(centers[12], truth[12].xyz, atol=1e-5)
    assert labels[12][3] == "3 hidden" and labels[12][2] == "2"   # hidden vehicle marked
    dets = rows_at(rrd, "/world/detections", "Boxes3D:centers")
    # detections are drawn in the world frame: LiDAR + ego translation
    np.testing.assert_allclose(
        dets[12], sensor[12].detections.xyz + truth[12].ego_pose[:3, 3], atol=1e-4
    )


def test_track_groups_partition_the_tracks(run, rrd):
    _, _, tracks = run
    groups = [rows_at(rrd, f"/world/tracks/{g}", "Boxes3D:centers")
              for g in ("confirmed", "coasting", "unconfirmed")]
    for f in (5, 15, N_FRAMES - 1):
        assert sum(len(g.get(f) or []) for g in groups) == len(tracks[f])
        assert len(groups[0].get(f) or []) == int((tracks[f].confirmed & tracks[f].matched).sum())


def test_counts_series(run, rrd):
    _, sensor, tracks = run
    confirmed = rows_at(rrd, "/metrics/counts/tracks/confirmed", "Scalars:scalars")
    ghosts = rows_at(rrd, "/metrics/counts/detections/ghost", "Scalars:scalars")
    hidden = rows_at(rrd, "/metrics/counts/truth/hidden", "Scalars:scalars")
    for f in (3, 15, 29):
        assert confirmed[f] == [float(tracks[f].confirmed.sum())]
        assert ghosts[f] == [1.0]
    assert hidden[15] == [1.0] and hidden[5] == [0.0]


def test_certainty_series_of_a_confirmed_track(run, rrd):
    _, _, tracks = run
    last = tracks[-1]
    tid = int(last.ids[last.confirmed][0])
    series = rows_at(rrd, f"/tracks/certainty/{tid}", "Scalars:scalars")
    assert max(series) == N_FRAMES - 1
    assert series[N_FRAMES - 1] == [pytest.approx(float(last.certainty[last.ids == tid][0]))]
    P = rows_at(rrd, f"/tracks/P/{tid}", "Scalars:scalars")
    assert P[N_FRAMES - 1] == pytest.approx(last.P_diag[last.ids == tid, :2][0].tolist())


def test_recording_id_deterministic_and_blueprint_present(run, rrd, tmp_path):
    from sim.viz import record_run, recording_id_for

    truth, sensor, tracks = run
    other = tmp_path / "again.rrd"
    record_run(other, "synthetic-seed0", truth[:3], sensor[:3], tracks[:3])
    ids = [rr.chunk.RrdReader(p).recordings()[0].recording_id for p in (rrd, other)]
    assert ids[0] == ids[1] == recording_id_for("synthetic-seed0")
    assert recording_id_for("synthetic-seed1") != ids[0]
    assert rr.chunk.RrdReader(rrd).blueprints(), "blueprint missing from the .rrd"


def test_flushing_in_pieces_keeps_every_frame(run, tmp_path):
    from sim.viz import RunRecorder

    truth, sensor, tracks = run
    path = tmp_path / "pieces.rrd"
    with RunRecorder(path, "pieces", flush_every=7) as rec:
        for tf, sf, tr in zip(truth, sensor, tracks, strict=False):
            rec.log_frame(tf.frame, tf.t, tf, sf, tr)
    assert sorted(rows_at(path, "/world/truth", "Boxes3D:centers")) == list(range(N_FRAMES))
    last = tracks[-1]
    tid = int(last.ids[last.confirmed][0])
    # a track's series spans flushes without gaps
    series = rows_at(path, f"/tracks/certainty/{tid}", "Scalars:scalars")
    alive = [f for f, tr in enumerate(tracks) if tid in tr.ids]
    assert sorted(series) == alive


def test_importing_sim_viz_does_not_load_rerun():
    import subprocess
    import sys

    code = "import sim.viz, sys; print('rerun' in sys.modules, 'matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.split() == ["False", "False"]
