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

REPO = Path(__file__).parents[1]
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
    from test_report import write_table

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
    (pub / "fig_gone.png").write_bytes(b"old figure")         # a figure of an earlier publish
    assert main(["report", str(study), "--publish", str(pub)]) == 0
    assert not (pub / "fig_gone.png").exists() and (pub / ".robmot-report").is_file()
    for folder in (REPO / "reports").iterdir():
        if folder.is_dir():
            from sim.io.outdir import REPORT, foreign_entries

            assert (folder / REPORT.marker).is_file(), folder
            assert foreign_entries(folder, REPORT) == [], folder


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
def test_track_failure_in_a_late_sequence_leaves_the_earlier_output_untouched(tmp_path, monkeypatch,
                                                                              capsys):
    import sim.cli.track as track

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
    import sim.cli.track as track

    det = casa_copy(tmp_path / "det", names=("0000", "0001"))
    calls = []

    def failing(path, *a, **kw):
        calls.append(path)
        if len(calls) == 2:
            raise ValueError("KITTI writer: refusing to write nan/inf")
        kitti.write_atomic(path, b"")

    monkeypatch.setattr(track, "write_rows", failing)
    with pytest.raises(ValueError):
        track.track_folder(det, tmp_path / "out", track.build_config(_args()))
    assert not (tmp_path / "out").exists() and hidden_leftovers(tmp_path) == []


def _args(**kw):
    import argparse

    from sim.cli.track import add_arguments

    p = argparse.ArgumentParser()
    add_arguments(p)
    return p.parse_args(["d", "o", "--preset", "casa", *kw.get("extra", [])])


def test_run_failure_during_the_write_leaves_the_old_run_folder(tmp_path, monkeypatch):
    import sim.runner as runner
    from sim.errors import UserError
    from sim.scenario import load_scenario

    s = load_scenario("parked_drift", ["duration=1"])
    out = tmp_path / "run"
    runner.run_scenario(s, out_dir=out)
    before = snapshot(out)

    def full(*a, **kw):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(runner, "write_tracks", full)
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
