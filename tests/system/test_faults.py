"""Fault injection (issue 16): bad inputs, a hostile environment and signals, as a careless or
hostile user would try them. Each case names the item of the issue it holds.

Data-loss cases check that every file that was there before is still there, byte for byte;
exit-code cases run the CLI in a subprocess (repeatedly and under CPU load where the fault
was a race); signal cases check for leftover processes and temporary folders.
"""
from __future__ import annotations

import gzip
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sim.cli import main
from sim.io import kitti

REPO = Path(__file__).parents[2]
CASA = REPO / "data" / "kitti" / "detections" / "casa"


def snapshot(root: Path) -> dict[str, bytes | None]:
    """Every entry under root: path -> bytes (None for a folder)."""
    out: dict[str, bytes | None] = {}
    for p in sorted(root.rglob("*")):
        rel = str(p.relative_to(root))
        out[rel] = None if p.is_dir() else p.read_bytes()
    return out


def hidden_leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if ".tmp-" in p.name or ".old-" in p.name)


def casa_copy(dst: Path, names=("0000", "0001")) -> Path:
    dst.mkdir(parents=True)
    for n in names:
        shutil.copyfile(CASA / f"{n}.txt.gz", dst / f"{n}.txt.gz")
    return dst


def user_folder(root: Path) -> Path:
    """A folder of a user's: a config.yaml (as a run folder has), notes, a subfolder."""
    root.mkdir(parents=True)
    (root / "config.yaml").write_text("port: 80\n")
    (root / "notes.md").write_text("hi\n")
    (root / "src").mkdir()
    (root / "src" / "main.py").write_text("print('mine')\n")
    return root


# --------------------------------------------------------------------------------------------
# 1. robmot run --out never deletes a user's folder
# --------------------------------------------------------------------------------------------
def test_run_refuses_a_folder_with_a_config_yaml_and_other_files(tmp_path, capsys):
    x = user_folder(tmp_path / "x")
    before = snapshot(x)
    assert main(["run", "parked_drift", "--set", "duration=1", "--out", str(x), "--quiet"]) == 2
    err = capsys.readouterr().err
    assert "is not a run folder" in err and "\n" not in err.strip()
    assert snapshot(x) == before and hidden_leftovers(tmp_path) == []


def test_run_refuses_a_marked_run_folder_with_a_foreign_file(tmp_path, capsys):
    out = tmp_path / "run"
    assert main(["run", "parked_drift", "--set", "duration=1", "--out", str(out), "--quiet"]) == 0
    (out / "notes.md").write_text("mine\n")
    before = snapshot(out)
    assert main(["run", "parked_drift", "--set", "duration=1", "--out", str(out), "--quiet"]) == 2
    assert "'notes.md', which robmot did not write" in capsys.readouterr().err
    assert snapshot(out) == before


def test_run_replaces_its_own_run_folder_byte_identically(tmp_path):
    out = tmp_path / "run"
    argv = ["run", "parked_drift", "--set", "duration=1", "--out", str(out), "--quiet"]
    assert main(argv) == 0
    first = snapshot(out)
    assert main(argv) == 0
    assert snapshot(out) == first and ".robmot-run" in first
    assert hidden_leftovers(tmp_path) == []


# --------------------------------------------------------------------------------------------
# 2. robmot report --publish overwrites only a published report
# --------------------------------------------------------------------------------------------
def _study_table(tmp_path) -> Path:
    from study_table import write_table

    write_table(tmp_path / "study")
    return tmp_path / "study"


def test_publish_refuses_a_folder_with_a_users_readme_and_figures(tmp_path, capsys):
    study = _study_table(tmp_path)
    pub = tmp_path / "pub"
    pub.mkdir()
    (pub / "README.md").write_text("# my project\n")
    (pub / "fig_mine.png").write_bytes(b"\x89PNG mine")
    before = snapshot(pub)
    assert main(["report", str(study), "--publish", str(pub)]) == 2
    assert "is not a published report" in capsys.readouterr().err
    assert snapshot(pub) == before


def test_publish_into_the_study_folder_is_refused_and_keeps_its_figures(tmp_path, capsys):
    study = _study_table(tmp_path)
    assert main(["report", str(study)]) == 0
    before = snapshot(study)
    assert any(k.startswith("fig_") for k in before)
    assert main(["report", str(study), "--publish", str(study)]) == 2
    assert "is not a published report" in capsys.readouterr().err
    assert snapshot(study) == before


def test_publish_replaces_a_published_report_and_the_committed_ones_are_marked(tmp_path):
    study = _study_table(tmp_path)
    pub = tmp_path / "pub"
    assert main(["report", str(study), "--publish", str(pub)]) == 0
    # a figure of an earlier publish, under a marker written before markers listed their
    # files (issue 26: a marked folder's own figures are those its marker lists)
    (pub / ".robmot-report").write_text("written by `robmot report --publish`\n")
    (pub / "fig_gone.png").write_bytes(b"old figure")
    assert main(["report", str(study), "--publish", str(pub)]) == 0
    assert not (pub / "fig_gone.png").exists() and (pub / ".robmot-report").is_file()
    from sim.io.outdir import REPORT, TUNED_REPORT, foreign_entries

    for folder in (REPO / "reports").iterdir():
        if folder.is_dir():
            kind = TUNED_REPORT if (folder / "presets").is_dir() else REPORT
            assert (folder / kind.marker).is_file(), folder
            assert foreign_entries(folder, kind) == [], folder


# --------------------------------------------------------------------------------------------
# 3. robmot track OUT: never overwrites a user's file, never leaves stale results
# --------------------------------------------------------------------------------------------
def test_track_refuses_an_out_folder_with_a_users_files(tmp_path, capsys):
    det = casa_copy(tmp_path / "det")
    out = tmp_path / "out"
    out.mkdir()
    (out / "0000.txt").write_text("my own 0000\n")
    (out / "0005.txt").write_text("stale\n")
    before = snapshot(out)
    assert main(["track", str(det), str(out), "--preset", "casa"]) == 2
    assert "is not a track folder" in capsys.readouterr().err
    assert snapshot(out) == before


def test_track_refuses_the_parent_of_the_detections(tmp_path, capsys):
    det = casa_copy(tmp_path / "parent" / "det")
    before = snapshot(tmp_path / "parent")
    assert main(["track", str(det), str(tmp_path / "parent"), "--preset", "casa"]) == 2
    assert snapshot(tmp_path / "parent") == before


def test_track_rerun_drops_stale_sequences_of_its_own_earlier_run(tmp_path, capsys):
    det = casa_copy(tmp_path / "det", names=("0000", "0001"))
    out = tmp_path / "out"
    assert main(["track", str(det), str(out), "--preset", "casa"]) == 0
    first = snapshot(out)
    assert sorted(first) == [".robmot-tracks", "0000.txt", "0001.txt"]
    (det / "0001.txt.gz").unlink()
    assert main(["track", str(det), str(out), "--preset", "casa"]) == 0
    assert sorted(snapshot(out)) == [".robmot-tracks", "0000.txt"]
    assert snapshot(out)["0000.txt"] == first["0000.txt"]
    assert hidden_leftovers(tmp_path) == []


# --------------------------------------------------------------------------------------------
# 4. a failure part-way leaves the output as it was
# --------------------------------------------------------------------------------------------
def test_track_failure_in_a_late_sequence_leaves_the_earlier_output_untouched(
    tmp_path, monkeypatch, capsys
):
    import sim.kitti.track as track  # where track_folder looks write_rows up

    det = casa_copy(tmp_path / "det", names=("0000", "0001", "0002"))
    out = tmp_path / "out"
    assert main(["track", str(det), str(out), "--preset", "casa"]) == 0
    before = snapshot(out)
    real, calls = track.write_rows, []

    def failing(path, *a, **kw):
        calls.append(path)
        if len(calls) == 2:
            raise OSError(28, "No space left on device", str(path))
        return real(path, *a, **kw)

    monkeypatch.setattr(track, "write_rows", failing)
    assert main(["track", str(det), str(out), "--preset", "casa", "--set", "sigma=2"]) == 2
    err = capsys.readouterr().err
    assert "no space left on the device" in err and "nothing was changed" in err
    assert snapshot(out) == before and hidden_leftovers(tmp_path) == []


def test_track_into_a_new_folder_writes_nothing_on_failure(tmp_path, monkeypatch):
    import sim.kitti.track as track  # where track_folder looks write_rows up

    det = casa_copy(tmp_path / "det", names=("0000", "0001"))
    calls = []

    def failing(path, *a, **kw):
        calls.append(path)
        if len(calls) == 2:
            raise ValueError("KITTI writer: refusing to write nan/inf")
        kitti.write_atomic(path, b"")

    monkeypatch.setattr(track, "write_rows", failing)
    with pytest.raises(ValueError):
        from sim.cli.track import build_config

        track.track_folder(det, tmp_path / "out", build_config(_args()))
    assert not (tmp_path / "out").exists() and hidden_leftovers(tmp_path) == []


def _args(**kw):
    import argparse

    from sim.cli.track import add_arguments

    p = argparse.ArgumentParser()
    add_arguments(p)
    return p.parse_args(["d", "o", "--preset", "casa", *kw.get("extra", [])])


def test_run_failure_during_the_write_leaves_the_old_run_folder(tmp_path, monkeypatch):
    import sim.run.folder as run_folder
    import sim.run.runner as runner
    from sim.base.errors import UserError
    from sim.run.scenario import load_scenario

    s = load_scenario("parked_drift", ["duration=1"])
    out = tmp_path / "run"
    runner.run_scenario(s, out_dir=out)
    before = snapshot(out)

    def full(*a, **kw):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(run_folder, "write_tracks", full)
    with pytest.raises(UserError, match="no space left"):
        runner.run_scenario(s.with_overrides(["seed=3"]), out_dir=out)
    assert snapshot(out) == before and hidden_leftovers(tmp_path) == []


def test_stale_temp_folders_of_dead_processes_are_swept(tmp_path):
    from sim.io.outdir import TRACKS, staged

    dead = _dead_pid()
    (tmp_path / f".out.tmp-{dead}-abcd").mkdir()
    (tmp_path / f".out.tmp-{dead}-abcd" / "0000.txt").write_text("half")
    (tmp_path / f".other.tmp-{dead}").mkdir()              # another folder's: not ours
    with staged(tmp_path / "out", TRACKS, "OUT") as tmp:
        (tmp / "0000.txt").write_text("x")
    assert sorted(p.name for p in tmp_path.iterdir()) == [f".other.tmp-{dead}", "out"]
    # a previous folder moved aside by a process killed between the two renames comes back
    os.replace(tmp_path / "out", tmp_path / f".out.old-{dead}-beef")
    from sim.io.outdir import sweep_stale

    sweep_stale(tmp_path / "out")
    assert (tmp_path / "out" / "0000.txt").read_text() == "x"


def _dead_pid() -> int:
    p = subprocess.Popen([sys.executable, "-c", "pass"])
    p.wait()
    return p.pid


# --------------------------------------------------------------------------------------------
# 5-7. no silent wrong results: huge, non-finite or degenerate values are refused
# --------------------------------------------------------------------------------------------
def casa_lines(n=40) -> list[str]:
    return gzip.decompress((CASA / "0000.txt.gz").read_bytes()).decode().splitlines()[:n]


def write_det(folder: Path, lines, name="0000.txt") -> Path:
    folder.mkdir(exist_ok=True)
    (folder / name).write_text("\n".join(lines) + "\n")
    return folder


def with_column(lines, col: int, value: str, row: int = 0):
    out = list(lines)
    toks = out[row].split()
    toks[col] = value
    out[row] = " ".join(toks)
    return out


def cli(argv, capsys):
    rc = main(argv)
    cap = capsys.readouterr()
    return rc, cap.err.strip()


@pytest.mark.parametrize("col,value,message", [
    (16, "1e308", "column 'score': expected |value| <= 1e+15"),            # 5
    (14, "1e308", "column 'z': expected |value| <= 1e+07"),                # 5
    (0, str(2**63 - 1), "column 'frame': expected 0 to 999,999"),          # 6
    (0, str(2**64), "column 'frame': expected 0 to 999,999"),              # 6
    (0, str(10**12), "column 'frame': expected 0 to 999,999"),             # 6
    (12, "nan", "column 'x': expected a finite number"),
])
def test_track_refuses_extreme_values_with_file_and_line(tmp_path, capsys, col, value, message):
    det = write_det(tmp_path / "det", with_column(casa_lines(), col, value, row=3))
    rc, err = cli(["track", str(det), str(tmp_path / "out"), "--preset", "casa"], capsys)
    assert rc == 2 and "0000.txt:4:" in err and message in err and "\n" not in err
    assert not (tmp_path / "out").exists()


def test_writer_never_writes_inf_and_what_it_writes_reads_back(tmp_path):
    big = 0.9e15
    kitti.write_tracking(tmp_path / "0000.txt", [0], [1], "Car", [[1.0, 2.0, 0.0]],
                         [[4.0, 2.0, 1.5]], [0.1], score=[big])
    assert kitti.read_sequence(tmp_path / "0000.txt").score[0] == pytest.approx(big)
    for score in (1e308, float("inf"), float("nan")):
        with pytest.raises(ValueError, match="refusing to write"):
            kitti.write_tracking(tmp_path / "0001.txt", [0], [1], "Car", [[1.0, 2.0, 0.0]],
                                 [[4.0, 2.0, 1.5]], [0.1], score=[score])
    with pytest.raises(ValueError, match="refusing to write"):
        kitti.write_tracking(tmp_path / "0001.txt", [0], [1], "Car", [[1e303, 2.0, 0.0]],
                             [[4.0, 2.0, 1.5]], [0.1], score=[1.0])
    assert not (tmp_path / "0001.txt").exists()


_IDENTITY = np.eye(3)   # pose_line's default rotation (read, never written)


def pose_line(frame, R=_IDENTITY, t=(0.0, 0.0, 0.0)) -> str:
    m = np.column_stack([np.asarray(R, float), np.asarray(t, float)])
    return f"{frame} " + " ".join(f"{v:.17g}" for v in m.ravel())


def _pose_case(tmp_path, poses: list[str]):
    lines = casa_lines(400)
    frames = sorted({int(line.split()[0]) for line in lines})
    lines = [line for line in lines if int(line.split()[0]) <= 3]
    det = write_det(tmp_path / "det", lines)
    (tmp_path / "pose").mkdir()
    (tmp_path / "pose" / "0000.txt").write_text("\n".join(poses) + "\n")
    return det, frames


@pytest.mark.parametrize("bad,message", [
    (dict(t=(1e308, 0, 0)), "expected a translation within 1e+07 m"),
    (dict(R=np.zeros((3, 3))), "expected a rotation"),
    (dict(R=2 * np.eye(3)), "expected a rotation"),
    (dict(R=np.diag([1.0, 1.0, -1.0])), "expected a rotation"),          # a mirror
])
def test_track_refuses_degenerate_poses(tmp_path, capsys, bad, message):
    poses = [pose_line(f) for f in range(4)]
    poses[2] = pose_line(2, **bad)
    det, _ = _pose_case(tmp_path, poses)
    rc, err = cli(["track", str(det), str(tmp_path / "out"), "--preset", "casa", "--poses",
                   str(tmp_path / "pose")], capsys)
    assert rc == 2 and "0000.txt:3: pose of frame 2" in err and message in err


def test_pose_file_longer_than_the_sequence_is_accepted_and_duplicates_refused(tmp_path, capsys):
    det, _ = _pose_case(tmp_path, [pose_line(f) for f in range(20)])          # 13
    rc, err = cli(["track", str(det), str(tmp_path / "out"), "--preset", "casa", "--poses",
                   str(tmp_path / "pose")], capsys)
    assert rc == 0, err
    (tmp_path / "pose" / "0000.txt").write_text(
        "\n".join([pose_line(f) for f in range(4)] + [pose_line(2)]) + "\n")    # 17
    rc, err = cli(["track", str(det), str(tmp_path / "out2"), "--preset", "casa", "--poses",
                   str(tmp_path / "pose")], capsys)
    assert rc == 2 and "0000.txt:5: frame 2 has a pose already (line 3)" in err


def test_pose_frame_numbers_are_bounded(tmp_path, capsys):
    det, _ = _pose_case(tmp_path, [pose_line(f) for f in range(4)] + [pose_line(10**10)])
    rc, err = cli(["track", str(det), str(tmp_path / "out"), "--preset", "casa", "--poses",
                   str(tmp_path / "pose")], capsys)
    assert rc == 2 and "0000.txt:5: expected a frame number 0 to 999,999" in err


def test_calibration_must_be_rigid(tmp_path, capsys):                              # 17
    from kitti_calib import R_RECT, TR_VELO_CAM

    det = write_det(tmp_path / "det", casa_lines())
    (tmp_path / "calib").mkdir()
    scaled = [3 * v for v in TR_VELO_CAM]
    (tmp_path / "calib" / "0000.txt").write_text(
        "R_rect " + " ".join(map(str, R_RECT)) + "\nTr_velo_cam " + " ".join(map(str, scaled)))
    rc, err = cli(["track", str(det), str(tmp_path / "out"), "--preset", "casa", "--calib",
                   str(tmp_path / "calib")], capsys)
    assert rc == 2 and "'Tr_velo_cam': expected a rotation" in err


@pytest.mark.parametrize("field,value", [("alpha_legit", "nan"), ("dt", "inf"),
                                         ("sigma", "inf"), ("q_v", "-inf")])
def test_non_finite_tracker_settings_are_refused(tmp_path, capsys, field, value):
    det = write_det(tmp_path / "det", casa_lines())
    rc, err = cli(["track", str(det), str(tmp_path / "out"), "--preset", "casa", "--set",
                   f"{field}={value}"], capsys)
    assert rc == 2 and f"TrackerConfig.{field}: expected a finite number" in err


@pytest.mark.parametrize("kw,message", [
    (dict(sigma="3"), "TrackerConfig.sigma: expected a finite number, got '3'"),      # 17
    (dict(use_validity="no"), "TrackerConfig.use_validity: expected true or false"),  # 17
    (dict(baseline_max_age=2.5), "TrackerConfig.baseline_max_age: expected an integer"),
])
def test_config_types_are_checked(kw, message):
    from robmot import preset

    with pytest.raises(ValueError, match=message):
        preset("casa", **kw)


@pytest.mark.parametrize("pose,message", [
    (np.eye(3), "expected a 4x4 matrix"),                                               # 17
    ([[1, 2], [3]], "expected a 4x4 matrix"),
    (np.full((4, 4), np.nan), "expected finite numbers"),
    (np.diag([2.0, 2.0, 2.0, 1.0]), "expected a rotation"),
])
def test_tracker_step_refuses_a_bad_ego_pose(pose, message):
    from robmot import Detections, Tracker, preset

    for backend in ("numpy", "numba"):
        with pytest.raises(ValueError, match=message):
            Tracker(preset("casa"), backend=backend).step(Detections.empty(), pose)


@pytest.mark.parametrize("field", ["xyz", "lwh", "yaw", "score"])
@pytest.mark.parametrize("value", [np.nan, np.inf, -np.inf, 1e308])
def test_detections_refuse_non_finite_and_huge_values(field, value):
    from robmot import Detections

    arrays = dict(xyz=np.zeros((2, 3)), lwh=np.ones((2, 3)), yaw=np.zeros(2), score=np.ones(2))
    arrays[field] = arrays[field].copy()
    arrays[field].flat[1] = value
    with pytest.raises(ValueError, match=f"Detections.{field}: expected finite values"):
        Detections(**arrays)


# --------------------------------------------------------------------------------------------
# 8. a bad study record is redone, never mixed into the table
# --------------------------------------------------------------------------------------------
TINY = {"name": "tiny", "scenarios": ["prolonged_occlusion"], "trackers": ["robmot"],
        "seeds": [0, 1], "grid": {"noise.sigma_scale": [1.0]}, "set": {"duration": 1.0}}


@pytest.fixture
def own_cache(tmp_path_factory, monkeypatch):
    monkeypatch.setenv("ROBMOT_CACHE", str(tmp_path_factory.getbasetemp() / "cache"))


def write_study(path: Path, data: dict) -> Path:
    import yaml

    path.write_text(yaml.safe_dump(data, sort_keys=False))
    return path


@pytest.mark.parametrize("change", [
    {"metrics": {"MOTA": "0.5"}}, {"metrics": {"MOTA": [1]}}, {"seed": "0"}, {"params": None},
    {"wall_s": "fast"}])
def test_an_invalid_record_is_redone_and_the_table_stays_typed(
    tmp_path, own_cache, capsys, change
):
    import json

    from sim.study import read_table, run_study, study_from_dict

    study = study_from_dict(TINY)
    out = tmp_path / "out"
    run_study(study, out, workers=1, progress=False)
    victim = out / "results.d" / f"{study.runs[0].run_id}.json"
    rec = json.loads(victim.read_text())
    for k, v in change.items():
        rec[k] = {**rec[k], **v} if isinstance(v, dict) and isinstance(rec[k], dict) else v
    victim.write_text(json.dumps(rec))
    again = run_study(study, out, workers=1, progress=False)
    assert (again.ran, again.skipped) == (1, 1)
    assert "invalid record" in capsys.readouterr().err
    table = read_table(out)
    assert str(table.schema.field("MOTA").type) == "double"
    assert str(table.schema.field("seed").type) == "int64"


# --------------------------------------------------------------------------------------------
# 9, 11, 12. signals and processes
# --------------------------------------------------------------------------------------------
def _children(pid: int) -> list[int]:
    out = []
    for p in Path("/proc").iterdir():
        if p.name.isdigit():
            try:
                stat = (p / "stat").read_text()
            except OSError:
                continue
            if int(stat.rsplit(")", 1)[1].split()[1]) == pid:
                out.append(int(p.name))
    return out


def _running(pid: int) -> bool:
    try:
        stat = Path(f"/proc/{pid}/stat").read_text()
    except OSError:
        return False
    return stat.rsplit(")", 1)[1].split()[0] != "Z"


def _start_study(tmp_path, seeds=40, workers=2, code="import sys; from sim.cli import main; "
                 "sys.exit(main())"):
    path = write_study(tmp_path / "s.yaml", dict(TINY, seeds={"count": seeds},
                                                 set={"duration": 4.0}))
    out = tmp_path / "out"
    cmd = [sys.executable, "-c", code, "study", str(path), "--out", str(out), "--workers",
           str(workers), "--no-report", "--quiet"]
    from child_signals import default_signals

    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                            text=True, env={**os.environ, "PYTHONPATH": str(REPO),
                                            "ROBMOT_CACHE": str(tmp_path / "cache")},
                            preexec_fn=default_signals)   # the tests signal it (issue 26)
    return proc, out


def _wait_for_workers(proc, n: int, timeout: float = 60.0) -> list[int]:
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        kids = [k for k in _children(proc.pid) if _running(k)]
        if len(kids) >= n:
            return kids
        time.sleep(0.05)
    raise AssertionError("the study's pool never started")


def _all_gone(pids, timeout: float = 10.0) -> bool:
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if not any(_running(p) for p in pids):
            return True
        time.sleep(0.05)
    return False


def test_sigterm_to_the_study_driver_ends_its_workers(tmp_path):
    import signal

    proc, out = _start_study(tmp_path)
    kids = _wait_for_workers(proc, 2)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)           # returns: no worker holds our pipes
    assert proc.returncode == 143, err
    assert "run the same command again to resume" in err
    assert _all_gone(kids)


def test_sigkill_to_the_study_driver_ends_its_workers_too(tmp_path):
    import signal

    proc, out = _start_study(tmp_path)
    kids = _wait_for_workers(proc, 2)
    proc.send_signal(signal.SIGKILL)
    proc.communicate(timeout=60)
    assert _all_gone(kids)                          # PR_SET_PDEATHSIG


def test_a_second_study_into_the_same_folder_is_refused(tmp_path, own_cache, capsys):
    proc, out = _start_study(tmp_path)
    try:
        _wait_for_workers(proc, 2)
        rc = main(["study", str(tmp_path / "s.yaml"), "--out", str(out), "--workers", "1",
                   "--no-report", "--quiet"])
        err = capsys.readouterr().err
        assert rc == 2 and f"another `robmot study` (pid {proc.pid}) is running" in err
    finally:
        proc.kill()
        proc.communicate(timeout=60)


SIGTERM_IN_WRITE = """
import os, signal, sys
import sim.run.folder as run_folder
real = run_folder.write_tracks
def write_tracks(*a, **kw):
    real(*a, **kw)
    os.kill(os.getpid(), signal.SIGTERM)
run_folder.write_tracks = write_tracks
from sim.cli import main
sys.exit(main())
"""


def test_sigterm_during_the_final_write_of_a_run_leaves_no_temp_folder(tmp_path):
    out = tmp_path / "run"
    proc = subprocess.run([sys.executable, "-c", SIGTERM_IN_WRITE, "run", "parked_drift",
                           "--set", "duration=1", "--out", str(out), "--quiet"], cwd=REPO,
                          capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(REPO)})
    assert proc.returncode == 143, proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == []


# --------------------------------------------------------------------------------------------
# 10. exit codes are part of the interface: 2 after an error, also under CPU load
# --------------------------------------------------------------------------------------------
def _error_cases(root: Path) -> dict[str, list[str]]:
    """name -> robmot argv that must print one error line and exit 2 (each read a KITTI
    file with pyarrow first, where the SIGABRT at exit used to come from)."""
    lines = gzip.decompress((CASA / "0001.txt.gz").read_bytes()).decode().splitlines()[:3000]
    cases = {}
    for name, col, value in (("nan_x", 12, "nan"), ("negative_size", 10, "-1")):
        det = write_det(root / name, with_column(lines, col, value, row=99))
        cases[name] = ["track", str(det), str(root / f"{name}-out"), "--preset", "casa"]
    det = write_det(root / "no_score", [" ".join(line.split()[:16]) for line in lines])
    cases["no_score"] = ["track", str(det), str(root / "no_score-out"), "--preset", "casa"]
    short = write_det(root / "short_pose_det", lines[:400])
    (root / "pose").mkdir()
    (root / "pose" / "0000.txt").write_text("0 1 0 0 0 0 1 0 0 0 0 1\n")
    cases["short_pose"] = ["track", str(short), str(root / "sp-out"), "--preset", "casa",
                           "--poses", str(root / "pose")]
    return cases


CLI = "import sys; from sim.cli import main; sys.exit(main())"


def _run_cli(argv, env=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", CLI, *argv], cwd=REPO,
                          capture_output=True, text=True, timeout=120,
                          env={**os.environ, "PYTHONPATH": str(REPO), **(env or {})})


def test_error_exit_codes_are_2_with_one_line(tmp_path):
    for name, argv in _error_cases(tmp_path).items():
        p = _run_cli(argv)
        assert p.returncode == 2, (name, p.returncode, p.stderr)
        assert len(p.stderr.strip().splitlines()) == 1, (name, p.stderr)


class cpu_load:
    """`n` busy processes for the duration of the block (ended by pid)."""

    def __init__(self, n: int = 3):
        self.n = n

    def __enter__(self):
        self.procs = [subprocess.Popen([sys.executable, "-c", "while True: pass"])
                      for _ in range(self.n)]
        return self

    def __exit__(self, *exc):
        for p in self.procs:
            p.kill()
            p.wait()
        return False


@pytest.mark.slow
def test_error_exit_codes_stay_2_under_cpu_load(tmp_path):
    cases = _error_cases(tmp_path)
    codes: dict[str, list[int]] = {name: [] for name in cases}
    with cpu_load(3):
        for _ in range(12):      # ~8 % of these aborted before (1 - 0.92**48: caught 98 %)
            for name, argv in cases.items():
                codes[name].append(_run_cli(argv).returncode)
    assert all(set(c) == {2} for c in codes.values()), codes


@pytest.mark.slow
def test_ctrl_c_at_fork_is_never_lost_under_cpu_load(tmp_path):
    from child_signals import CTRL_C_AT_FORK

    with cpu_load(2):
        for i in range(4):
            (tmp_path / str(i)).mkdir()
            proc, out = _start_study(tmp_path / str(i), seeds=20, code=CTRL_C_AT_FORK)
            _, err = proc.communicate(timeout=120)
            assert proc.returncode == 130, err


# --------------------------------------------------------------------------------------------
# 13. everyday environment problems: one line, exit 2, checked before the work
# --------------------------------------------------------------------------------------------
def test_output_under_a_file_or_dot_is_refused_before_any_work(tmp_path, capsys):
    det = casa_copy(tmp_path / "det", names=("0000",))
    (tmp_path / "file").write_text("x")
    for out, message in ((tmp_path / "file" / "out", "is a file, not a folder"),
                         (Path("."), "must name a folder of its own")):
        rc, err = cli(["track", str(det), str(out), "--preset", "casa"], capsys)
        assert rc == 2 and message in err and "\n" not in err
        rc, err = cli(["run", "parked_drift", "--set", "duration=1", "--out", str(out),
                       "--quiet"], capsys)
        assert rc == 2 and message in err


def test_read_only_output_is_one_line(tmp_path, monkeypatch, capsys):
    import errno

    import sim.io.outdir as outdir

    det = casa_copy(tmp_path / "det", names=("0000",))

    def read_only(*a, **kw):
        raise OSError(errno.EROFS, "Read-only file system", str(tmp_path / "out"))

    monkeypatch.setattr(outdir, "_swap", read_only)
    rc, err = cli(["track", str(det), str(tmp_path / "out"), "--preset", "casa"], capsys)
    assert rc == 2 and "read-only file system" in err and "nothing was changed" in err
    assert hidden_leftovers(tmp_path) == [] and not (tmp_path / "out").exists()


def test_an_unreadable_detections_folder_is_one_line(tmp_path, monkeypatch, capsys):
    det = casa_copy(tmp_path / "det", names=("0000",))
    real = Path.iterdir

    def denied(self):
        if self == det:
            raise PermissionError(13, "Permission denied", str(self))
        return real(self)

    monkeypatch.setattr(Path, "iterdir", denied)
    rc, err = cli(["track", str(det), str(tmp_path / "out"), "--preset", "casa"], capsys)
    assert rc == 2 and "cannot list the detections folder (Permission denied)" in err


def test_any_os_error_of_the_environment_is_one_line(tmp_path, monkeypatch, capsys):
    import sim.cli.track as track

    def full(*a, **kw):
        raise OSError(28, "No space left on device", "/somewhere")

    monkeypatch.setattr(track, "track_folder", full)
    rc, err = cli(["track", str(tmp_path), str(tmp_path / "out"), "--preset", "casa"], capsys)
    assert rc == 2 and err == "robmot track: error: /somewhere: No space left on device"


@pytest.mark.parametrize("argv,flag", [
    (["run", "parked_drift", "--set", "duration=1", "--quiet", "--rerun", "{dir}"], "--rerun"),
    (["regress", "--case", "parked_drift", "--junit", "{file}/x.xml"], "--junit"),
    (["view", "{run}", "--png", "{dir}", "--no-rrd"], "--png"),
])
def test_bad_output_file_paths_are_found_before_the_work(tmp_path, capsys, argv, flag):
    import time

    (tmp_path / "d").mkdir()
    (tmp_path / "f").write_text("x")
    run = tmp_path / "run"
    if "{run}" in argv:
        assert main(["run", "parked_drift", "--set", "duration=1", "--out", str(run),
                     "--quiet"]) == 0
        capsys.readouterr()
    argv = [a.format(dir=tmp_path / "d", file=tmp_path / "f", run=run) for a in argv]
    if argv[0] == "run":
        argv += ["--out", str(tmp_path / "out")]
    t0 = time.perf_counter()
    rc, err = cli(argv, capsys)
    assert rc == 2 and flag in err and time.perf_counter() - t0 < 5
    assert not (tmp_path / "out").exists()


def test_publish_path_is_checked_before_the_report_is_drawn(tmp_path, capsys, monkeypatch):
    import sim.report.report as report

    study = _study_table(tmp_path)
    (tmp_path / "f").write_text("x")
    monkeypatch.setattr(report, "sections", lambda *a: pytest.fail("drew the report"))
    rc, err = cli(["report", str(study), "--publish", str(tmp_path / "f")], capsys)
    assert rc == 2 and "--publish exists and is not a folder" in err


def test_corrupt_study_folder_files_are_one_line(tmp_path, own_cache, capsys):
    path = write_study(tmp_path / "s.yaml", dict(TINY, seeds=[0]))
    out = tmp_path / "out"
    assert main(["study", str(path), "--out", str(out), "--no-report", "--quiet"]) == 0
    (out / "study.yaml").write_bytes(b"\xff\xfe\x00garbage: [")
    rc, err = cli(["study", str(path), "--out", str(out), "--no-report", "--quiet"], capsys)
    assert rc == 2 and "holds the results of study None" in err
    (tmp_path / "out2").mkdir()
    (tmp_path / "out2" / ".robmot-study").write_text("")   # a study folder (issue 26) ...
    (tmp_path / "out2" / "results.d").write_text("a file")  # ... with a file for a folder
    (tmp_path / "out2" / "study.yaml").write_text(path.read_text())
    rc, err = cli(["study", str(path), "--out", str(tmp_path / "out2"), "--no-report",
                   "--quiet"], capsys)
    assert rc == 2 and "results.d: expected a folder of the study" in err
    bad = tmp_path / "bad.yaml"
    bad.write_bytes(b"\xff\xfe\x00\x01")
    rc, err = cli(["study", str(bad), "--out", str(tmp_path / "o3")], capsys)
    assert rc == 2 and "a UTF-8 text file" in err
    rc, err = cli(["run", str(bad), "--out", str(tmp_path / "o4")], capsys)
    assert rc == 2 and "a UTF-8 text file" in err


def test_tracks_from_duplicates_are_refused_and_an_empty_file_is_no_tracks(tmp_path, capsys):
    out = tmp_path / "ours"
    argv = ["run", "parked_drift", "--set", "duration=2", "--quiet"]
    assert main([*argv, "--out", str(out)]) == 0
    lines = (out / "tracks" / "0000.txt").read_text().splitlines()
    (tmp_path / "dup.txt").write_text("\n".join(lines + lines[:1]) + "\n")
    rc, err = cli([*argv, "--out", str(tmp_path / "o1"), "--tracks-from",
                   str(tmp_path / "dup.txt")], capsys)
    assert rc == 2 and "more than once (one row per track and frame)" in err
    (tmp_path / "empty.txt").write_text("")
    rc, err = cli([*argv, "--out", str(tmp_path / "o2"), "--tracks-from",
                   str(tmp_path / "empty.txt")], capsys)
    assert rc == 0, err


@pytest.mark.parametrize("override,message", [
    ("source.actors.0.speed=1.0e+308", "within ±1e+06"),
    ("source.actors.0.speed=400", "<= 300.0"),
])
def test_absurd_scenario_numbers_are_refused(tmp_path, capsys, override, message):
    rc, err = cli(["run", "parked_drift", "--set", "duration=1", "--set", override, "--out",
                   str(tmp_path / "o")], capsys)
    assert rc == 2 and message in err


# --------------------------------------------------------------------------------------------
# 14. sizes bounded up front
# --------------------------------------------------------------------------------------------
BOMB = "".join(f"{c}: &{c} [" + ",".join([f"*{p}"] * 9) + "]\n"
               for p, c in zip("abcdefgh", "bcdefghi", strict=False))


@pytest.mark.parametrize("where", ["name", "source"])
def test_a_yaml_alias_bomb_is_refused_at_once(tmp_path, capsys, where):
    import resource
    import time

    body = 'a: &a ["lol","lol","lol","lol","lol","lol","lol","lol","lol"]\n' + BOMB
    if where == "name":
        text = body + "name: *i\n"
    else:
        text = body + "name: x\nduration: 1.0\nsource: {name: scripted, config: *i}\n"
    (tmp_path / "bomb.yaml").write_text(text)
    before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    t0 = time.perf_counter()
    rc, err = cli(["run", str(tmp_path / "bomb.yaml"), "--out", str(tmp_path / "o")], capsys)
    assert rc == 2 and "no aliases" in err and len(err) < 400
    assert time.perf_counter() - t0 < 5
    assert resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before < 200_000   # KiB


def test_config_error_messages_stay_one_short_line():
    from sim.base.errors import ConfigError

    big = [list(range(1000))] * 1000
    assert len(str(ConfigError("f.yaml", "name", "a string", big))) < 300


@pytest.mark.parametrize("override,message", [
    ("duration=1.0e+9", "within ±1e+06"),
    ("duration=20000.0", "<= 10000.0"),
    ("dt=1.0e-9", "at most 100,000 frames"),
])
def test_huge_scenarios_are_refused_before_they_run(tmp_path, capsys, override, message):
    rc, err = cli(["run", "parked_drift", "--set", override, "--out", str(tmp_path / "o")],
                  capsys)
    assert rc == 2 and message in err


def test_huge_studies_are_refused_before_they_expand(tmp_path, capsys):
    import time

    seeds = write_study(tmp_path / "seeds.yaml", dict(TINY, seeds={"count": 10**9}))
    grid = write_study(tmp_path / "grid.yaml", dict(TINY, grid={
        "noise.sigma_scale": [0.1 * i for i in range(1, 161)],
        "noise.ghost_birth_rate": [0.01 * i for i in range(160)],
        "noise.sigma_range_k": [0.001 * i for i in range(100)]}))
    runs = write_study(tmp_path / "runs.yaml", dict(TINY, seeds={"count": 50_000},
                                                    grid={"noise.sigma_scale": [1.0, 2.0, 3.0]}))
    for path, message in ((seeds, "seeds.count': expected an integer <= 100000"),
                          (grid, "at most 100,000 parameter points, got 2,560,000"),
                          (runs, "at most 100,000 runs, got 150,000")):
        t0 = time.perf_counter()
        rc, err = cli(["study", str(path), "--out", str(tmp_path / "o")], capsys)
        assert rc == 2 and message in err, err
        assert time.perf_counter() - t0 < 5


# --------------------------------------------------------------------------------------------
# 16. nothing skipped without a word
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("kind", ["folder", "broken_link", "fifo"])
def test_a_non_file_named_like_a_sequence_is_an_error(tmp_path, capsys, kind):
    det = casa_copy(tmp_path / "det", names=("0000",))
    odd = det / "0001.txt"
    if kind == "folder":
        odd.mkdir()
    elif kind == "broken_link":
        odd.symlink_to(tmp_path / "nowhere.txt")
    else:
        os.mkfifo(odd)
    rc, err = cli(["track", str(det), str(tmp_path / "out"), "--preset", "casa"], capsys)
    assert rc == 2 and "0001.txt: named like a sequence file but is" in err


# --------------------------------------------------------------------------------------------
# 17. minor
# --------------------------------------------------------------------------------------------
def test_a_regress_tolerance_that_cannot_fail_is_refused(tmp_path, capsys):
    import json

    base = json.loads((REPO / "scenarios" / "regress" / "baseline-robmot.json").read_text())
    case = next(iter(base["cases"].values()))
    next(iter(case["metrics"].values()))["tolerance"]["abs"] = 1e308
    (tmp_path / "b.json").write_text(json.dumps(base))
    rc, err = cli(["regress", "--baseline", str(tmp_path / "b.json")], capsys)
    assert rc == 2 and "a tolerance that can still fail" in err


# --------------------------------------------------------------------------------------------
# property tests: random non-finite and extreme values never pass silently
# --------------------------------------------------------------------------------------------
from hypothesis import HealthCheck, given, settings  # noqa: E402  (the property tests' own)
from hypothesis import strategies as st  # noqa: E402  (the property tests' own)

EXTREME = st.sampled_from([np.nan, np.inf, -np.inf, 1e308, -1e308, 1e7, 1.5e7, -0.0, 5e-324])
VALUE = st.floats(-60, 60) | EXTREME


def _finite_rows(rows) -> bool:
    return all(np.all(np.isfinite(getattr(rows, k))) for k in ("xyz", "lwh", "yaw", "certainty"))


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.integers(0, 6), VALUE, VALUE, VALUE, VALUE), min_size=1,
                max_size=40), st.sampled_from(["numpy", "numba"]))
def test_tracker_step_refuses_or_stays_finite(boxes, backend):
    from robmot import Detections, Tracker, preset

    tracker = Tracker(preset("casa"), backend=backend)
    for t in range(7):
        rows = [b for b in boxes if b[0] == t]
        xyz = np.array([[x, y, 0.0] for _, x, y, _, _ in rows]).reshape(-1, 3)
        yaw = np.array([a for *_, a, _ in rows])
        score = np.array([s for *_, s in rows])
        try:
            dets = Detections(xyz, np.tile([4.0, 1.8, 1.5], (len(rows), 1)), yaw, score)
        except ValueError as exc:
            assert "expected finite values" in str(exc)
            assert not (np.all(np.abs(xyz) <= 1e7) and np.all(np.abs(yaw) <= 1e7)
                        and np.all(np.abs(score) <= 1e7))
            continue
        tracks = tracker.step(dets)
        for k in ("xyz", "xyz_pred", "velocity", "P_diag", "certainty"):
            assert np.all(np.isfinite(getattr(tracks, k))), k


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(st.integers(-2, 12) | st.sampled_from([2**62, 10**12]), VALUE,
                          VALUE, VALUE), min_size=0, max_size=40))
def test_track_sequence_refuses_or_stays_finite(boxes):
    from robmot import preset, track_sequence

    k = len(boxes)
    frame = np.array([b[0] for b in boxes], dtype=np.int64)
    xyz = np.array([[x, y, 0.0] for _, x, y, _ in boxes]).reshape(k, 3)
    score = np.array([s for *_, s in boxes])
    try:
        rows = track_sequence(frame, xyz, np.tile([4.0, 1.8, 1.5], (k, 1)), np.zeros(k), score,
                              preset("casa"))
    except ValueError as exc:
        msg = str(exc)
        assert "expected finite values" in msg or "frame numbers must be 0 to" in msg, msg
        return
    assert _finite_rows(rows)
    assert np.all(frame >= 0) and np.all(frame < 10**7)


KITTI_TOKEN = (st.sampled_from(["nan", "inf", "-inf", "1e308", "-1e308", "1e7", "1.1e7",
                                "1e16", "-1", "0", "3.5", "abc", "", "1e", "0x10"])
               | st.floats(-100, 100).map(repr))


@settings(
    max_examples=150, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(st.lists(st.tuples(st.sampled_from(["0", "3", "-1", str(2**63 - 1), str(2**64),
                                           "999999", "1000000", "x"]),
                          st.integers(0, 16), KITTI_TOKEN), max_size=8))
def test_kitti_reader_refuses_with_file_and_line_or_reads_bounded_values(tmp_path, changes):
    from sim.base.errors import UserError

    lines = casa_lines(8)
    for i, (frame, col, tok) in enumerate(changes):
        toks = lines[i].split()
        toks[0] = frame
        toks[col if col else 1] = tok if col else toks[1]
        lines[i] = " ".join(t for t in toks)
    path = tmp_path / "0000.txt"
    path.write_text("\n".join(lines) + "\n")
    try:
        seq = kitti.read_sequence(path)
    except UserError as exc:
        assert str(exc).startswith(str(path)) and "\n" not in str(exc)
        return
    assert np.all((seq.frame >= 0) & (seq.frame <= kitti.MAX_FRAME))
    for arr in (seq.xyz_cam, seq.hwl, seq.bbox2d, seq.rotation_y, seq.alpha):
        assert np.all(np.abs(arr) <= kitti.MAX_ABS)
    assert np.all(np.abs(seq.score) <= kitti.MAX_ABS_SCORE)


# a lean install (`pip install robmot-testbed` without extras): a command that needs an extra
# says which, in one line, exit 2 — not a ModuleNotFoundError traceback
_WITHOUT = """
import sys
sys.modules[sys.argv[1]] = None          # `import <module>` now raises ModuleNotFoundError
from sim.cli import main
sys.exit(main(sys.argv[2:]))
"""


@pytest.mark.parametrize("module, extra, argv", [
    ("trackeval", "testbed", ["eval", "data/kitti/label_02", "--split", "0001"]),
    ("optuna", "testbed", ["tune", "--detections", "data/kitti/detections/casa", "--labels",
                           "data/kitti/label_02", "--preset", "casa", "--split", "0000",
                           "--budget", "1", "--out", "{tmp}/p.yaml"]),
])
def test_a_missing_extra_is_named_in_one_line(tmp_path, module, extra, argv):
    argv = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    r = subprocess.run([sys.executable, "-c", _WITHOUT, module, *argv], cwd=REPO,
                       capture_output=True, text=True)
    assert r.returncode == 2, r.stderr
    line = r.stderr.strip().splitlines()
    assert len(line) == 1 and "Traceback" not in r.stderr
    assert f"package '{module}' of the '{extra}' extra" in line[0]
    assert f".[{extra}]" in line[0]
    assert not (tmp_path / "p.yaml").exists()


def test_the_extra_of_a_module():
    from sim.cli import _extra_of

    assert _extra_of("trackeval.datasets") == "testbed"
    assert _extra_of("rerun") == "rerun" and _extra_of("ray.util") == "ray"
    assert _extra_of("numpy") is None and _extra_of(None) is None
