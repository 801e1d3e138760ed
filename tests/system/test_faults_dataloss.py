"""Fault injection, round two (issue 26, cases 1-8): a user's existing file is never changed or
removed. Each test names the case of the issue it holds.

Data-loss cases check every file that was there before, byte for byte; Ctrl-C cases interrupt
the real command in a subprocess at a forced moment and check that the old output is whole
and no temporary file is left.
"""
from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from child_signals import default_signals
from test_faults import casa_copy, hidden_leftovers, snapshot

from sim.cli import main

REPO = Path(__file__).parents[2]


def cli(argv, capsys) -> tuple[int, str]:
    rc = main(argv)
    return rc, capsys.readouterr().err.strip()


def ok(argv, capsys) -> None:
    """A setup step: the command succeeds (its output is dropped)."""
    assert main(argv) == 0
    capsys.readouterr()


def one_line(err: str) -> bool:
    return len(err.splitlines()) == 1


def one_error(err: str) -> bool:
    """One error line, the last (after a command's own progress lines)."""
    lines = err.splitlines()
    return sum(": error: " in line for line in lines) == 1 and ": error: " in lines[-1]


def tree(root: Path) -> dict[str, bytes | None]:
    """snapshot() with hidden entries too (every byte under root)."""
    return snapshot(root)


# --------------------------------------------------------------------------------------------
# 1. a writer's folder is checked by its marker's list of files, not by names
# --------------------------------------------------------------------------------------------
RUN_ARGV = ["run", "parked_drift", "--set", "duration=1", "--quiet", "--out"]


def test_track_refuses_a_users_file_named_like_a_sequence(tmp_path, capsys):
    det = casa_copy(tmp_path / "det", names=("0000",))
    out = tmp_path / "r2"
    ok(["track", str(det), str(out), "--preset", "casa"], capsys)
    (out / "2024-budget.txt").write_text("rent 1200\n")
    before = tree(out)
    rc, err = cli(["track", str(det), str(out), "--preset", "casa"], capsys)
    assert rc == 2 and one_line(err)
    assert "'2024-budget.txt', which robmot did not write" in err
    assert tree(out) == before and hidden_leftovers(tmp_path) == []


def test_track_refuses_an_own_file_the_user_changed(tmp_path, capsys):
    det = casa_copy(tmp_path / "det", names=("0000",))
    out = tmp_path / "r2"
    ok(["track", str(det), str(out), "--preset", "casa"], capsys)
    with open(out / "0000.txt", "a") as fh:
        fh.write("# my note\n")
    before = tree(out)
    rc, err = cli(["track", str(det), str(out), "--preset", "casa"], capsys)
    assert rc == 2 and one_line(err) and "'0000.txt', which was changed since" in err
    assert tree(out) == before


def test_run_refuses_a_users_file_inside_a_run_subfolder(tmp_path, capsys):
    out = tmp_path / "r1"
    ok(RUN_ARGV + [str(out)], capsys)
    (out / "truth" / "notes.txt").write_text("mine\n")
    before = tree(out)
    rc, err = cli(RUN_ARGV + [str(out)], capsys)
    assert rc == 2 and one_line(err) and "'truth/notes.txt', which robmot did not write" in err
    assert tree(out) == before and hidden_leftovers(tmp_path) == []


def test_run_refuses_a_link_in_place_of_its_own_file(tmp_path, capsys):
    out = tmp_path / "r1"
    ok(RUN_ARGV + [str(out)], capsys)
    (tmp_path / "mine.json").write_text("{}\n")
    (out / "metrics.json").unlink()
    (out / "metrics.json").symlink_to(tmp_path / "mine.json")
    before = tree(tmp_path)
    rc, err = cli(RUN_ARGV + [str(out)], capsys)
    assert rc == 2 and "'metrics.json', a link or special file robmot did not write" in err
    assert tree(tmp_path) == before


@pytest.mark.parametrize("name", ["README.md", "fig_dir.png"])
@pytest.mark.parametrize("marker", ["listed", "old"])
def test_publish_refuses_a_folder_named_like_its_own_file(tmp_path, capsys, name, marker):
    from study_table import write_table

    study = tmp_path / "study"
    write_table(study)
    pub = tmp_path / "pub3"
    ok(["report", str(study), "--publish", str(pub)], capsys)
    if marker == "old":          # a marker written before markers listed their files
        (pub / ".robmot-report").write_text("written by `robmot report --publish`\n")
    if (pub / name).exists():
        (pub / name).unlink()
    (pub / name).mkdir()
    (pub / name / "mine.txt").write_text("a user's file\n")
    before = tree(pub)
    rc, err = cli(["report", str(study), "--publish", str(pub)], capsys)
    assert rc == 2 and one_line(err), err
    assert f"'{name}/', a folder robmot did not write" in err
    assert tree(pub) == before and hidden_leftovers(tmp_path) == []


def test_an_old_marker_falls_back_to_the_writers_exact_names(tmp_path, capsys):
    det = casa_copy(tmp_path / "det", names=("0000",))
    out = tmp_path / "r2"
    ok(["track", str(det), str(out), "--preset", "casa"], capsys)
    (out / ".robmot-tracks").write_text("written by `robmot track`\n")     # no list
    (out / "2024-budget.txt").write_text("rent 1200\n")    # matched the old name pattern
    before = tree(out)
    rc, err = cli(["track", str(det), str(out), "--preset", "casa"], capsys)
    assert rc == 2 and "'2024-budget.txt', which robmot did not write" in err
    assert tree(out) == before
    (out / "2024-budget.txt").unlink()            # only its own names: replaced, re-marked
    ok(["track", str(det), str(out), "--preset", "casa"], capsys)
    from sim.io.outdir import read_manifest

    m = read_manifest(out / ".robmot-tracks")
    assert m is not None and sorted(m["files"]) == ["0000.txt"]
    assert m["files"]["0000.txt"][0] == (out / "0000.txt").stat().st_size


# --------------------------------------------------------------------------------------------
# 4, 5. robmot view: the recording is written aside; an output is never an input or another
# output
# --------------------------------------------------------------------------------------------
def child(code: str, argv, env=None) -> subprocess.CompletedProcess:
    """The real command in a child with the default signal handlers."""
    return subprocess.run([sys.executable, "-c", code, *map(str, argv)], cwd=REPO,
                          capture_output=True, text=True, timeout=300,
                          preexec_fn=default_signals,
                          env={**os.environ, "PYTHONPATH": str(REPO), **(env or {})})


# Ctrl-C inside the recording, after its first columnar send: the recording is half written
CTRL_C_IN_RECORDING = """
import os, signal, sys
import sim.viz.rerun_rec as rr
real = rr.RunRecorder.flush
def flush(self):
    real(self)
    os.kill(os.getpid(), signal.SIGINT)
rr.RunRecorder.flush = flush
from sim.cli import main
sys.exit(main())
"""


@pytest.fixture(scope="module")
def viewed_run(tmp_path_factory):
    """A run folder with its recording (robmot view), built once."""
    pytest.importorskip("rerun")
    out = tmp_path_factory.mktemp("view") / "r3"
    assert main(RUN_ARGV + [str(out)]) == 0
    assert main(["view", str(out)]) == 0
    return out


def test_ctrl_c_in_view_keeps_the_old_recording_whole(viewed_run, tmp_path):
    import shutil

    run = tmp_path / "r3"
    shutil.copytree(viewed_run, run, symlinks=True)
    before = tree(run)
    assert before["recording.rrd"]
    p = child(CTRL_C_IN_RECORDING, ["view", run])
    assert p.returncode == 130, p.stderr
    assert tree(run) == before                   # the old recording.rrd and its marker
    from sim.io.outdir import RUN, foreign_entry

    assert foreign_entry(run, RUN) is None        # still a run folder robmot may replace


def test_view_enters_its_recording_in_the_run_folders_list(viewed_run, tmp_path, capsys):
    import shutil

    from sim.io.outdir import RUN, foreign_entry, read_manifest

    run = tmp_path / "r3"
    shutil.copytree(viewed_run, run, symlinks=True)
    m = read_manifest(run / ".robmot-run")
    assert m["files"]["recording.rrd"][0] == (run / "recording.rrd").stat().st_size
    assert foreign_entry(run, RUN) is None
    ok(RUN_ARGV + [str(run)], capsys)            # the next run replaces it whole
    assert not (run / "recording.rrd").exists() and hidden_leftovers(tmp_path) == []


def test_view_refuses_a_users_recording_rrd_in_the_run_folder(viewed_run, tmp_path, capsys):
    import shutil

    run = tmp_path / "r3"
    shutil.copytree(viewed_run, run, symlinks=True)
    (run / "recording.rrd").write_bytes(b"my own recording")
    before = tree(run)
    rc, err = cli(["view", str(run)], capsys)
    assert rc == 2 and one_line(err) and "recording.rrd robmot did not write" in err
    assert tree(run) == before


@pytest.mark.parametrize("case", ["out_is_config", "out_is_tracks", "png_is_out"])
def test_view_refuses_an_output_that_is_an_input_or_another_output(viewed_run, tmp_path,
                                                                     capsys, case):
    import shutil

    run = tmp_path / "r3"
    shutil.copytree(viewed_run, run, symlinks=True)
    (tmp_path / "x.png").write_bytes(b"\x89PNG my picture")
    argv = {"out_is_config": ["--out", run / "config.yaml"],
            "out_is_tracks": ["--out", run / "tracks" / ".." / "tracks" / "0000.txt"],
            "png_is_out": ["--png", tmp_path / "x.png", "--out", tmp_path / "x.png"]}[case]
    before = tree(tmp_path)
    rc, err = cli(["view", str(run), *map(str, argv)], capsys)
    assert rc == 2 and one_line(err), err
    assert ("is also the input RUN_DIR" in err) if case != "png_is_out" else \
        ("--out is also --png" in err)
    assert tree(tmp_path) == before


# --------------------------------------------------------------------------------------------
# 2. a study folder is one robmot study marked, not any folder holding a study.yaml
# --------------------------------------------------------------------------------------------
def tiny_study(path: Path) -> Path:
    from test_faults import TINY, write_study

    return write_study(path, TINY)


def test_study_refuses_a_users_folder_holding_a_study_yaml(tmp_path, capsys):
    my = tmp_path / "my"
    my.mkdir()
    study = tiny_study(my / "study.yaml")
    (my / "report.md").write_text("# my report\n")
    (my / "fig_keep.png").write_bytes(b"\x89PNG keep")
    before = tree(my)
    rc, err = cli(["study", str(study), "--out", str(my), "--quiet"], capsys)
    assert rc == 2 and one_error(err), err
    assert "is not a study folder (no .robmot-study marker" in err
    assert tree(my) == before


def test_study_resumes_its_own_folder_and_refuses_a_users_report_in_it(tmp_path, capsys):
    study = tiny_study(tmp_path / "s.yaml")
    out = tmp_path / "out"
    ok(["study", str(study), "--out", str(out), "--quiet", "--workers", "1"], capsys)
    assert (out / ".robmot-study").is_file() and (out / "report.md").is_file()
    ok(["study", str(study), "--out", str(out), "--quiet", "--workers", "1"], capsys)
    (out / "fig_keep.png").write_bytes(b"\x89PNG keep")          # a user's figure in it
    before = tree(out)
    rc, err = cli(["study", str(study), "--out", str(out), "--quiet", "--workers", "1"], capsys)
    assert rc == 2 and one_error(err) and "'fig_keep.png', which robmot did not write" in err
    assert tree(out) == before
    # a study folder written before the marker (study.yaml, results): still resumed
    (out / "fig_keep.png").unlink()
    (out / ".robmot-study").unlink()
    (out / ".robmot-study-report").unlink()
    ok(["study", str(study), "--out", str(out), "--quiet", "--workers", "1"], capsys)
    assert (out / ".robmot-study").is_file()


# --------------------------------------------------------------------------------------------
# 3. robmot report DIR: built aside, swapped in; Ctrl-C leaves the old report or the new one
# --------------------------------------------------------------------------------------------
CTRL_C_AT = """
import os, signal, sys
import sim.report.report as report
real = report.Report.figure
def figure(self, *a, **kw):
    real(self, *a, **kw)
    if len(self.figures) == 2 and os.environ["WHEN"] == "drawing":
        os.kill(os.getpid(), signal.SIGINT)
report.Report.figure = figure
real_replace = os.replace
def replace(src, dst, *a, **kw):
    real_replace(src, dst, *a, **kw)
    if (os.environ["WHEN"] == "swapping" and str(dst).endswith(".png")
            and not os.environ.get("DONE")):
        os.environ["DONE"] = "1"
        os.kill(os.getpid(), signal.SIGINT)
os.replace = replace
from sim.cli import main
sys.exit(main())
"""


def _two_tables(tmp_path) -> tuple[Path, Path]:
    """A study folder whose report is written, and the results table of another study."""
    import pyarrow.compute as pc
    import pyarrow.parquet as pq
    from study_table import write_table

    study = tmp_path / "study"
    write_table(study)
    assert main(["report", str(study)]) == 0
    t = pq.read_table(study / "results.parquet")
    other = tmp_path / "other.parquet"
    pq.write_table(t.filter(pc.equal(t["noise.profile"], "casa")), other)
    return study, other


def _figures_linked(folder: Path) -> set[str]:
    import re

    return set(re.findall(r"\]\((fig_[^)]+\.png)\)", (folder / "report.md").read_text()))


def test_ctrl_c_while_the_report_is_drawn_keeps_the_old_report_whole(tmp_path):
    study, other = _two_tables(tmp_path)
    import shutil

    shutil.copyfile(other, study / "results.parquet")
    before = {k: v for k, v in tree(study).items() if k != "results.parquet"}
    p = child(CTRL_C_AT, ["report", study], env={"WHEN": "drawing"})
    assert p.returncode == 130, p.stderr
    after = {k: v for k, v in tree(study).items() if k != "results.parquet"}
    assert after == before                     # report.md, every fig_*.png, the list
    assert _figures_linked(study) <= {k for k in after if k.startswith("fig_")}


def test_ctrl_c_while_the_report_is_swapped_in_leaves_the_new_report_whole(tmp_path):
    study, other = _two_tables(tmp_path)
    import shutil

    shutil.copyfile(other, study / "results.parquet")
    p = child(CTRL_C_AT, ["report", study], env={"WHEN": "swapping"})
    assert p.returncode == 130, p.stderr
    interrupted = tree(study)
    assert main(["report", str(study)]) == 0          # the same report, uninterrupted
    assert tree(study) == interrupted
    figs = {k for k in interrupted if k.startswith("fig_")}
    assert _figures_linked(study) == figs and not hidden_leftovers(study)


def test_report_refuses_a_users_file_under_its_names(tmp_path, capsys):
    study, _ = _two_tables(tmp_path)
    capsys.readouterr()
    (study / "fig_mine.png").write_bytes(b"\x89PNG mine")
    before = tree(study)
    rc, err = cli(["report", str(study)], capsys)
    assert rc == 2 and one_line(err) and "'fig_mine.png', which robmot did not write" in err
    assert tree(study) == before


# --------------------------------------------------------------------------------------------
# 6, 7. robmot tune and fit-profile: the figure beside --out is replaced only when tune drew
# it; an output that is an input is refused up front
# --------------------------------------------------------------------------------------------
KITTI = REPO / "data" / "kitti"
TUNE = ["tune", "--detections", str(KITTI / "detections" / "second"), "--calib",
        str(KITTI / "calib"), "--split", "0003", "--preset", "second", "--set",
        "output=online", "--budget", "1", "--workers", "1", "--quiet"]


def test_tune_refuses_to_overwrite_an_unrelated_figure(tmp_path, capsys):
    tu2 = tmp_path / "tu2"
    tu2.mkdir()
    (tu2 / "b.png").write_bytes(b"\x89PNG\r\n\x1a\n my own picture")
    before = tree(tu2)
    rc, err = cli(TUNE + ["--out", str(tu2 / "b.yaml")], capsys)
    assert rc == 2 and one_line(err) and "is not a figure robmot tune drew" in err
    assert tree(tu2) == before                  # no preset file, no journal either


def test_tune_replaces_its_own_figure(tmp_path, capsys):
    from sim.io.files import png_writer

    out = tmp_path / "b.yaml"
    ok(TUNE + ["--out", str(out)], capsys)
    assert png_writer(tmp_path / "b.png") == "robmot tune"
    (tmp_path / "b.png").unlink()
    ok(TUNE + ["--out", str(out)], capsys)          # resumed: nothing to run, drawn again
    assert png_writer(tmp_path / "b.png") == "robmot tune"
    ok(TUNE + ["--out", str(out)], capsys)          # its own figure: replaced
    assert png_writer(tmp_path / "b.png") == "robmot tune"


def test_tune_refuses_its_start_file_as_out(tmp_path, capsys):
    s = tmp_path / "s.yaml"
    s.write_text("# my start\npreset: second\nset: {output: online, alpha_legit: 2.5}\n")
    before = tree(tmp_path)
    argv = [a for a in TUNE if a not in ("--preset", "second")]
    rc, err = cli(argv + ["--config", str(s), "--out", str(tmp_path / "." / "s.yaml")], capsys)
    assert rc == 2 and one_line(err) and "--out is also the input --config" in err
    assert tree(tmp_path) == before


def test_derive_virconv_refuses_its_input_as_out_and_a_derived_profile(tmp_path, capsys):
    import shutil

    pv = tmp_path / "pvrcnn.yaml"
    shutil.copyfile(REPO / "data" / "profiles" / "pvrcnn.yaml", pv)
    shutil.copyfile(REPO / "data" / "profiles" / "virconv.yaml", tmp_path / "vc.yaml")
    before = tree(tmp_path)
    rc, err = cli(["fit-profile", "--derive-virconv", str(pv), "--out", str(pv)], capsys)
    assert rc == 2 and one_line(err) and "--out is also the input --derive-virconv" in err
    rc, err = cli(["fit-profile", "--derive-virconv", str(tmp_path / "vc.yaml"), "--out",
                   str(tmp_path / "vc2.yaml")], capsys)
    assert rc == 2 and one_line(err) and "already derived" in err
    assert tree(tmp_path) == before
    ok(["fit-profile", "--derive-virconv", str(pv), "--out", str(tmp_path / "vc3.yaml")], capsys)
    assert (tmp_path / "vc3.yaml").read_bytes() == (REPO / "data" / "profiles" /
                                                    "virconv.yaml").read_bytes()


# --------------------------------------------------------------------------------------------
# 8. sim-to-real and tune-online --work: only a folder they marked, or a new or empty one
# --------------------------------------------------------------------------------------------
def _foreign_work(root: Path) -> Path:
    root.mkdir()
    (root / "results.json").write_text('{"mine": 1}\n')
    (root / "casa" / "real" / "robmot").mkdir(parents=True)
    (root / "casa" / "real" / "robmot" / "notes.txt").write_text("a user's file\n")
    return root


@pytest.mark.parametrize("command, marker", [
    (["sim-to-real", "--detectors", "casa", "--seeds", "2"], ".robmot-sim-to-real-work"),
    (["tune-online", "--budget", "1", "--sim-budget", "1"], ".robmot-tune-online-work"),
])
def test_work_folders_refuse_a_folder_they_do_not_own(tmp_path, capsys, command, marker):
    work = _foreign_work(tmp_path / "DIR")
    before = tree(tmp_path)
    rc, err = cli(command + ["--work", str(work), "--out", str(tmp_path / "report")], capsys)
    assert rc == 2 and one_line(err), err
    assert "--work exists and is not a" in err and f"create the empty file {marker}" in err
    assert tree(tmp_path) == before                 # nothing written, report folder included
    rc, err = cli(command + ["--work", str(tmp_path / "X"), "--out", str(tmp_path / "X")],
                  capsys)
    assert rc == 2 and ("--work is also --out" in err or "are the same folder" in err)
    assert not (tmp_path / "X").exists()


def test_claim_folder_marks_a_new_folder_and_keeps_using_it(tmp_path):
    from sim.base.errors import UserError
    from sim.io.outdir import SIM_TO_REAL_WORK, TUNE_ONLINE_WORK, claim_folder

    work = tmp_path / "w"
    claim_folder(work, SIM_TO_REAL_WORK, "--work")
    assert (work / ".robmot-sim-to-real-work").is_file()
    (work / "casa").mkdir()
    claim_folder(work, SIM_TO_REAL_WORK, "--work")       # its own: used again
    with pytest.raises(UserError, match="is not a tune-online work folder"):
        claim_folder(work, TUNE_ONLINE_WORK, "--work")   # another command's
    (tmp_path / "empty").mkdir()
    claim_folder(tmp_path / "empty", TUNE_ONLINE_WORK, "--work")
    assert (tmp_path / "empty" / ".robmot-tune-online-work").is_file()


# --------------------------------------------------------------------------------------------
# the test suite itself: a child a test signals gets the default handlers, also when the
# suite was started with SIGINT ignored (a background job, nohup)
# --------------------------------------------------------------------------------------------
def test_a_signalled_child_gets_the_default_handlers_when_ours_are_ignored():
    code = ("import signal; print(signal.getsignal(signal.SIGINT) is signal.default_int_handler, "
            "signal.getsignal(signal.SIGTERM) == signal.SIG_DFL)")
    old = signal.signal(signal.SIGINT, signal.SIG_IGN), signal.signal(signal.SIGTERM,
                                                                      signal.SIG_IGN)
    try:
        inherited = subprocess.run([sys.executable, "-c", code], capture_output=True,
                                   text=True, timeout=60).stdout.split()
        given = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                               timeout=60, preexec_fn=default_signals).stdout.split()
    finally:
        signal.signal(signal.SIGINT, old[0])
        signal.signal(signal.SIGTERM, old[1])
    assert inherited == ["False", "False"]        # what the child would otherwise start with
    assert given == ["True", "True"]


def test_the_committed_reports_stay_replaceable_by_their_writers():
    """Their markers predate the lists: the fallback (the writer's exact names, plain files)
    still takes them as the writer's, so `robmot reproduce` and `--publish` can regenerate
    them."""
    from sim.io.outdir import REPORT, TUNED_REPORT, foreign_entry, read_manifest

    folders = [f for f in sorted((REPO / "reports").iterdir()) if f.is_dir()]
    assert len(folders) >= 8
    for folder in folders:
        kind = TUNED_REPORT if (folder / "presets").is_dir() else REPORT
        assert (folder / kind.marker).is_file(), folder
        if read_manifest(folder / kind.marker) is None:
            assert foreign_entry(folder, kind) is None, folder


def test_check_distinct_sees_through_links_and_dots(tmp_path):
    from sim.base.errors import UserError
    from sim.io.outdir import check_distinct

    a = tmp_path / "a.yaml"
    a.write_text("x\n")
    os.link(a, tmp_path / "hard.yaml")
    (tmp_path / "soft.yaml").symlink_to(a)
    for same in (tmp_path / "hard.yaml", tmp_path / "soft.yaml", tmp_path / "." / "a.yaml"):
        with pytest.raises(UserError, match="--out is also the input --config"):
            check_distinct({"--out": same}, {"--config": a})
    check_distinct({"--out": tmp_path / "b.yaml"}, {"--config": a})        # another file: fine
    assert a.read_text() == "x\n"


def test_a_killed_views_temporary_file_does_not_block_the_next_run(viewed_run, tmp_path,
                                                                   capsys):
    import shutil

    from test_faults import _dead_pid

    run = tmp_path / "r3"
    shutil.copytree(viewed_run, run, symlinks=True)
    (run / f".recording.rrd.tmp-{_dead_pid()}-beef").write_bytes(b"half a recording")
    (run / f".notes.txt.tmp-{_dead_pid()}-beef").write_bytes(b"not one of the run's names")
    before = tree(run)
    rc, err = cli(RUN_ARGV + [str(run)], capsys)
    assert rc == 2 and "'.notes.txt.tmp-" in err and tree(run) == before
    (run / next(n for n in before if n.startswith(".notes"))).unlink()
    ok(RUN_ARGV + [str(run)], capsys)             # the dead view's temporary file goes too
    assert not [p for p in run.iterdir() if ".tmp-" in p.name]


def test_view_out_naming_the_run_folders_recording_enters_it_in_the_list(viewed_run, tmp_path,
                                                                         capsys):
    import shutil

    from sim.io.outdir import RUN, foreign_entry

    run = tmp_path / "r3"
    shutil.copytree(viewed_run, run, symlinks=True)
    (run / "recording.rrd").unlink()
    ok(["view", str(run), "--out", str(run / "." / "recording.rrd")], capsys)
    assert (run / "recording.rrd").stat().st_size > 0 and foreign_entry(run, RUN) is None


def test_sim_to_real_refused_by_its_own_checks_leaves_no_work_folder(tmp_path, capsys):
    rc, err = cli(["sim-to-real", "--detectors", "virconv2", "--work", str(tmp_path / "new"),
                   "--out", str(tmp_path / "report")], capsys)
    assert rc == 2 and one_line(err) and sorted(tmp_path.iterdir()) == []


def test_run_rerun_into_its_own_folder_keeps_it_replaceable(tmp_path, capsys):
    pytest.importorskip("rerun")
    out = tmp_path / "r1"
    ok(RUN_ARGV + [str(out), "--rerun", str(out / "recording.rrd")], capsys)
    from sim.io.outdir import RUN, foreign_entry

    assert (out / "recording.rrd").stat().st_size > 0 and foreign_entry(out, RUN) is None
    ok(RUN_ARGV + [str(out)], capsys)
    assert not (out / "recording.rrd").exists() and hidden_leftovers(tmp_path) == []
