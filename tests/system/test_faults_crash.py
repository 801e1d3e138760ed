"""Fault injection, round two (issue 26): the crash cases 9-18 and the unclear cases 28-30.
Each test names the case it holds.

A one-line error case asserts exit code 2 and exactly one stderr line naming the file or the
field, and that nothing half-written was left behind. Cases that need a read-only mount or a
full disk make a real one in a private mount namespace (`unshare -m`, root) and are skipped
where that is not possible.
"""
from __future__ import annotations

import gzip
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from sim.base.errors import ConfigError, UserError
from sim.cli import main

REPO = Path(__file__).parents[2]
KITTI = REPO / "data" / "kitti"
LABELS = KITTI / "label_02"
CALIB = KITTI / "calib"
CASA = KITTI / "detections" / "casa"
SECOND = KITTI / "detections" / "second"
SEQ = "0003"                     # a short training sequence (144 frames, train-minus-val)
CLI = "import sys; from sim.cli import main; sys.exit(main())"


def cli(argv, capsys) -> tuple[int, list[str]]:
    """(exit code, stderr lines) of one robmot command run in this process."""
    rc = main([str(a) for a in argv])
    err = capsys.readouterr().err
    return rc, [ln for ln in err.splitlines() if ln.strip()]


def one_line(rc, lines, *needles) -> str:
    assert rc == 2, lines
    assert len(lines) == 1, lines
    for n in needles:
        assert str(n) in lines[0], (n, lines[0])
    return lines[0]


def entries(root: Path) -> list[str]:
    return sorted(str(p.relative_to(root)) for p in root.rglob("*"))


def text_of(path: Path) -> bytes:
    return gzip.decompress(path.read_bytes()) if path.name.endswith(".gz") else path.read_bytes()


def copy_seq(src: Path, dst: Path, seq: str = SEQ, edit=None) -> Path:
    """DST/SEQ.txt from SRC/SEQ.txt.gz, its bytes passed through edit(bytes) -> bytes."""
    dst.mkdir(parents=True, exist_ok=True)
    data = text_of(src / f"{seq}.txt.gz")
    (dst / f"{seq}.txt").write_bytes(edit(data) if edit else data)
    return dst


def latin1_type(line_no: int):
    """An edit: the type 'Car' of line `line_no` (1-based) written 'C\\xe4r' (Latin-1)."""
    def edit(data: bytes) -> bytes:
        lines = data.split(b"\n")
        assert b" Car " in lines[line_no - 1]
        lines[line_no - 1] = lines[line_no - 1].replace(b" Car ", b" C\xe4r ", 1)
        return b"\n".join(lines)
    return edit


def first_car_line(data: bytes) -> int:
    return next(i for i, ln in enumerate(data.split(b"\n"), 1) if b" Car " in ln)


def unshare_available() -> bool:
    if not shutil.which("unshare") or os.geteuid() != 0:
        return False
    p = subprocess.run(["unshare", "-m", "sh", "-c", "mount -t tmpfs -o size=4k tmpfs /mnt"],
                       capture_output=True)
    return p.returncode == 0


needs_unshare = pytest.mark.skipif(not unshare_available(),
                                   reason="needs root and unshare -m to mount")


def run_in_namespace(setup: str, argv, timeout=300) -> subprocess.CompletedProcess:
    """robmot ARGV in a private mount namespace after the shell commands `setup`."""
    import shlex

    cmd = setup + " && exec " + shlex.join([sys.executable, "-c", CLI, *map(str, argv)])
    return subprocess.run(["unshare", "-m", "sh", "-c", cmd], cwd=REPO, capture_output=True,
                          text=True, timeout=timeout,
                          env={**os.environ, "PYTHONPATH": str(REPO)})


def err_lines(p: subprocess.CompletedProcess) -> list[str]:
    return [ln for ln in p.stderr.splitlines() if ln.strip()]


# --------------------------------------------------------------------------------------------
# 9. a non-UTF-8 byte in a KITTI file is one line naming file and line, in every reader
# --------------------------------------------------------------------------------------------
def _bad_labels(tmp_path) -> tuple[Path, int]:
    line = first_car_line(text_of(LABELS / f"{SEQ}.txt.gz"))
    return copy_seq(LABELS, tmp_path / "labels", edit=latin1_type(line)), line


def _bad_detections(tmp_path) -> tuple[Path, int]:
    line = first_car_line(text_of(CASA / f"{SEQ}.txt.gz"))
    return copy_seq(CASA, tmp_path / "det", edit=latin1_type(line)), line


@pytest.mark.parametrize("command", ["track", "eval-tracks", "eval-labels", "calibrate-truth",
                                     "calibrate-detections", "fit-profile-labels",
                                     "fit-profile-detections", "kitti-source"])
def test_a_latin1_byte_in_any_kitti_file_is_one_line_with_file_and_line(tmp_path, capsys,
                                                                        command):
    if command.endswith("labels") or command in ("calibrate-truth", "kitti-source",
                                                  "eval-tracks"):
        folder, line = _bad_labels(tmp_path)      # eval-tracks: the labels as tracks
    else:
        folder, line = _bad_detections(tmp_path)
    out = tmp_path / "out"
    argv = {
        "track": ["track", folder, out, "--preset", "casa", "--calib", CALIB],
        "eval-tracks": ["eval", folder, "--split", SEQ],
        "eval-labels": ["eval", CASA, "--labels", folder, "--split", SEQ],
        "calibrate-truth": ["calibrate", "--truth", folder, "--detections", CASA, "--calib",
                            CALIB, "--split", SEQ],
        "calibrate-detections": ["calibrate", "--truth", LABELS, "--detections", folder,
                                 "--calib", CALIB, "--split", SEQ],
        "fit-profile-labels": ["fit-profile", "--labels", folder, "--detections", CASA,
                               "--split", SEQ, "--out", tmp_path / "p.yaml"],
        "fit-profile-detections": ["fit-profile", "--labels", LABELS, "--detections", folder,
                                   "--split", SEQ, "--out", tmp_path / "p.yaml"],
        "kitti-source": ["run", "kitti_replay", "--set", f"source.sequence={SEQ}", "--set",
                         f"source.labels={folder}", "--set", "duration=1", "--out", out,
                         "--quiet"],
    }[command]
    rc, lines = cli(argv, capsys)
    one_line(rc, lines, f"{folder / (SEQ + '.txt')}:{line}:", "byte 0xe4", "not UTF-8")
    assert "Traceback" not in lines[0] and "UnicodeDecodeError" not in lines[0]
    assert not out.exists() and not (tmp_path / "p.yaml").exists()


def test_the_reader_names_the_line_of_the_bad_byte_and_reads_valid_utf8(tmp_path):
    from sim.io.kitti import read_sequence

    line = "0 Car -1 -1 -10 100 100 200 200 1.5 1.6 3.9 0 1.7 10 0 9\n"
    (tmp_path / "0000.txt").write_bytes(line.encode() * 2 + b"1 C\xe4r" + line[5:].encode())
    with pytest.raises(UserError, match=r"0000.txt:3: byte 0xe4 \(character 4 of the line\)"):
        read_sequence(tmp_path / "0000.txt")
    (tmp_path / "0001.txt").write_bytes(line.encode() + line.replace("Car", "Cär").encode())
    seq = read_sequence(tmp_path / "0001.txt")          # valid UTF-8 is read as it is
    assert list(seq.type) == ["Car", "Cär"]


# --------------------------------------------------------------------------------------------
# 10. a UTF-8 byte order mark at the start of a tracks or labels file is dropped
# --------------------------------------------------------------------------------------------
def _eval_json(argv, capsys) -> dict:
    rc = main([str(a) for a in argv] + ["--json", "--no-by-range"])
    out = capsys.readouterr()
    assert rc == 0, out.err
    return json.loads(out.out)


def test_a_byte_order_mark_in_tracks_and_labels_is_dropped_and_scores_are_unchanged(tmp_path,
                                                                                   capsys):
    bom = lambda data: b"\xef\xbb\xbf" + data  # noqa: E731
    tracks = copy_seq(LABELS, tmp_path / "tracks")            # the labels as tracks: 100 %
    tracks_bom = copy_seq(LABELS, tmp_path / "tracks_bom", edit=bom)
    labels_bom = copy_seq(LABELS, tmp_path / "labels_bom", edit=bom)
    plain = _eval_json(["eval", tracks, "--split", SEQ], capsys)["combined"]
    assert plain["HOTA"] == pytest.approx(100.0)             # eval --json: percent
    with_bom = _eval_json(["eval", tracks_bom, "--split", SEQ], capsys)["combined"]
    both = _eval_json(["eval", tracks_bom, "--labels", labels_bom, "--split", SEQ],
                      capsys)["combined"]
    for key in ("HOTA", "MOTA", "IDF1", "IDSW", "FP", "FN"):
        assert with_bom[key] == plain[key] and both[key] == plain[key], key


def test_the_reader_drops_a_byte_order_mark(tmp_path):
    from sim.io.kitti import read_sequence

    line = b"0 Car -1 -1 -10 100 100 200 200 1.5 1.6 3.9 0 1.7 10 0 9\n"
    (tmp_path / "0000.txt").write_bytes(b"\xef\xbb\xbf" + line)
    seq = read_sequence(tmp_path / "0000.txt")
    assert len(seq) == 1 and seq.frame[0] == 0 and seq.type[0] == "Car"
    assert seq.layout == "detection"


def test_track_reads_detections_with_a_byte_order_mark(tmp_path, capsys):
    plain = copy_seq(CASA, tmp_path / "det")
    marked = copy_seq(CASA, tmp_path / "det_bom", edit=lambda d: b"\xef\xbb\xbf" + d)
    for d in (plain, marked):
        rc, lines = cli(["track", d, tmp_path / f"{d.name}-out", "--preset", "casa", "--calib",
                         CALIB], capsys)
        assert rc == 0, lines
    assert ((tmp_path / "det-out" / f"{SEQ}.txt").read_bytes()
            == (tmp_path / "det_bom-out" / f"{SEQ}.txt").read_bytes())


# --------------------------------------------------------------------------------------------
# 11. huge and very many track ids: remapped to 0..n-1 before TrackEval, memory bounded
# --------------------------------------------------------------------------------------------
def _with_ids(data: bytes, new_id) -> bytes:
    out = []
    for ln in data.decode().splitlines():
        t = ln.split()
        if t and int(t[1]) >= 0:
            t[1] = str(new_id(int(t[1])))
        out.append(" ".join(t))
    return ("\n".join(out) + "\n").encode()


def test_huge_track_ids_score_as_the_same_tracks_with_small_ids(tmp_path, capsys):
    """A real tracker's output (CasA, robmot track) scored with its ids as written and with
    them moved to 1e11 + id (one of them 2**63 - 1): the same scores, range bins too."""
    det = copy_seq(CASA, tmp_path / "det")
    small = tmp_path / "small"
    assert main(["track", str(det), str(small), "--preset", "casa", "--calib", str(CALIB)]) == 0
    capsys.readouterr()
    huge = tmp_path / "huge"
    huge.mkdir()
    (huge / f"{SEQ}.txt").write_bytes(_with_ids((small / f"{SEQ}.txt").read_bytes(),
                                                lambda i: 2**63 - 1 if i == 0
                                                else 100_000_000_000 + i))
    assert b"9223372036854775807 Car" in (huge / f"{SEQ}.txt").read_bytes()
    runs = []
    for d in (small, huge):
        rc = main(["eval", str(d), "--split", SEQ, "--json"])
        out = capsys.readouterr()
        assert rc == 0, out.err
        runs.append(json.loads(out.out)["combined"])
    a, b = runs
    assert 30 < a["HOTA"] < 100 and a["FP"] > 0 and a["by_range"]["0-30"]["HOTA"] is not None
    assert b == a


def test_huge_label_ids_and_ids_past_2_53_that_differ_by_one_stay_apart(tmp_path, capsys):
    """TrackEval reads ids as float64: 2**60 and 2**60 + 1 would be one id without the remap
    (two tracks merged: IDSW 0 where there is a switch)."""
    plain = copy_seq(LABELS, tmp_path / "plain")
    labels = copy_seq(LABELS, tmp_path / "labels", edit=lambda d: _with_ids(
        d, lambda i: 2**62 + i))
    base = _eval_json(["eval", plain, "--split", SEQ], capsys)["combined"]
    same = _eval_json(["eval", plain, "--labels", labels, "--split", SEQ], capsys)["combined"]
    assert same["HOTA"] == base["HOTA"] == pytest.approx(100.0)
    # tracks whose ids 0 and 1 become 2**60 and 2**60 + 1: still two tracks, as with 0 and 1
    tracks = copy_seq(LABELS, tmp_path / "tracks", edit=lambda d: _with_ids(
        d, lambda i: 2**60 + i))
    got = _eval_json(["eval", tracks, "--split", SEQ], capsys)["combined"]
    assert got["IDSW"] == base["IDSW"] == 0 and got["HOTA"] == pytest.approx(100.0)


def test_very_many_distinct_ids_are_refused_up_front_with_the_bound(tmp_path, capsys,
                                                                    monkeypatch):
    import sim.kitti.evaluate as ev

    monkeypatch.setattr(ev, "MAX_ID_PAIRS", 10_000)   # the real bound needs a 30 MB file
    MAX_ID_PAIRS = ev.MAX_ID_PAIRS
    car = "Car 0 0 0 100 100 200 200 1.5 1.6 3.9 0 1.7 10 0 9"
    lines = [f"{k % 144} {k} {car}" for k in range(20_000)]     # every row its own id
    (tmp_path / "many").mkdir()
    (tmp_path / "many" / f"{SEQ}.txt").write_text("\n".join(lines) + "\n")
    rc, err = cli(["eval", tmp_path / "many", "--split", SEQ], capsys)
    msg = one_line(rc, err, f"{SEQ}.txt", "20,000 distinct Car track ids",
                   f"more than the {MAX_ID_PAIRS:,} scored per sequence")
    assert "MemoryError" not in msg


# --------------------------------------------------------------------------------------------
# 12. a truncated or corrupt tune journal: one line naming it and the bad line, and the way
#     to drop the partial trial
# --------------------------------------------------------------------------------------------
def _tune_argv(out: Path, budget: int) -> list:
    return ["tune", "--detections", SECOND, "--calib", CALIB, "--split", SEQ, "--preset",
            "second", "--budget", str(budget), "--workers", "1", "--out", out, "--quiet"]


@pytest.fixture(scope="module")
def journal(tmp_path_factory) -> bytes:
    """The journal of a real 2-trial search."""
    out = tmp_path_factory.mktemp("tune") / "t.yaml"
    p = subprocess.run([sys.executable, "-c", CLI, *map(str, _tune_argv(out, 2))], cwd=REPO,
                       capture_output=True, text=True, timeout=600,
                       env={**os.environ, "PYTHONPATH": str(REPO)})
    assert p.returncode == 0, p.stderr
    return out.with_name("t.optuna.journal").read_bytes()


def test_a_truncated_journal_is_one_line_and_its_truncate_command_resumes(tmp_path, capsys,
                                                                          journal):
    import re
    import shlex

    db = tmp_path / "t.optuna.journal"
    db.write_bytes(journal[:-40])                     # the last record cut short
    n_lines = journal.count(b"\n")
    rc, err = cli(_tune_argv(tmp_path / "t.yaml", 3), capsys)
    msg = one_line(rc, err, f"{db}:{n_lines}:", "ends mid-record", "truncate -s")
    assert db.read_bytes() == journal[:-40]           # not touched
    assert not (tmp_path / "t.yaml").exists()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["t.optuna.journal"]
    cmd = re.search(r"`(truncate -s \d+ [^`]+)`", msg).group(1)
    offset = int(shlex.split(cmd)[2])
    assert offset == len(journal) - len(journal.splitlines(keepends=True)[-1])
    subprocess.run(shlex.split(cmd), check=True)      # the documented way to drop it
    rc, err = cli(_tune_argv(tmp_path / "t.yaml", 3), capsys)
    assert rc == 0, err
    from sim.tune.search import read_trials

    trials = read_trials(db)
    assert len(trials) == 3 and trials[0].start      # the dropped trial was asked again


@pytest.mark.parametrize("damage,problem", [
    (lambda j: j.replace(b'"op_code"', b'"op_c\xffde"', 3), "not a complete journal record"),
    (lambda j: j[:len(j) // 2] + b"\n" + j[len(j) // 2:], "not a complete journal record"),
    (lambda j: j + b"{\"op_code\": 5, \"trial_id\"", "ends mid-record"),
])
def test_a_damaged_journal_line_is_one_line_naming_it(tmp_path, capsys, journal, damage,
                                                      problem):
    db = tmp_path / "t.optuna.journal"
    bad = damage(journal)
    db.write_bytes(bad)
    rc, err = cli(_tune_argv(tmp_path / "t.yaml", 3), capsys)
    msg = one_line(rc, err, f"{db}:", problem, "truncate -s")
    assert db.read_bytes() == bad and not (tmp_path / "t.yaml").exists()
    assert "JSONDecodeError" not in msg and "UnicodeDecodeError" not in msg


def test_a_well_formed_record_optuna_cannot_replay_is_one_line(tmp_path, capsys, journal):
    db = tmp_path / "t.optuna.journal"
    db.write_bytes(journal + b'{"op_code": 6, "trial_id": 99, "state": 1}\n')
    rc, err = cli(_tune_argv(tmp_path / "t.yaml", 3), capsys)
    one_line(rc, err, str(db), "does not replay", "delete it")


# --------------------------------------------------------------------------------------------
# 13. tune: --range and --seed checked against the fields' bounds before any work
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("extra,needles", [
    (["--range", "sigma=-5:-1"], ["--range sigma=-5:-1", "expected > 0"]),
    (["--range", "sigma_est_certainty=0:3"], ["--range sigma_est_certainty=0:3",
                                              "expected > 0"]),
    (["--set", "use_validity=false", "--range", "baseline_max_age=1:99999999999"],
     ["--range baseline_max_age", "0 to 1,000,000"]),
    (["--seed", "-1"], ["--seed -1", "0 to 4,294,967,295"]),
    (["--seed", str(2**64)], ["--seed", "0 to 4,294,967,295"]),
])
def test_tune_ranges_and_seed_out_of_bounds_are_refused_before_any_work(tmp_path, capsys, extra,
                                                                        needles):
    rc, err = cli(_tune_argv(tmp_path / "t.yaml", 2) + extra, capsys)
    one_line(rc, err, *needles)
    assert list(tmp_path.iterdir()) == []            # no journal, no lock, no preset file


# --------------------------------------------------------------------------------------------
# 14. integer settings past their bound: a ValueError naming field and bound
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("value", [2**70, 99999999999999999999, -1, 1_000_001])
def test_preset_refuses_an_int_field_past_its_bound(value):
    from robmot import preset

    with pytest.raises(ValueError, match=r"TrackerConfig\.baseline_max_age: expected an "
                                         r"integer from 0 to 1,000,000"):
        preset("casa", baseline_max_age=value)
    assert preset("casa", baseline_max_age=1_000_000).baseline_max_age == 1_000_000


def test_track_set_of_a_huge_int_is_one_line(tmp_path, capsys):
    rc, err = cli(["track", CASA, tmp_path / "out", "--preset", "casa", "--set",
                   "baseline_max_age=99999999999999999999"], capsys)
    msg = one_line(rc, err, "baseline_max_age", "0 to 1,000,000")
    assert "OverflowError" not in msg and not (tmp_path / "out").exists()


# --------------------------------------------------------------------------------------------
# 15. a coasting box pushed past the KITTI writer's bound: the track ends there
# --------------------------------------------------------------------------------------------
def test_a_track_coasting_past_the_kitti_bound_ends_there(tmp_path, capsys):
    from sim.io.kitti import MAX_ABS, read_sequence

    det = tmp_path / "det"
    det.mkdir()
    rows = [f"{f} Car -1 -1 -10 100 100 200 200 1.5 1.6 3.9 0 1.7 {9e6 + 3e4 * f:.1f} 0 9"
            for f in range(20)]
    rows.append("200 Car -1 -1 -10 100 100 200 200 1.5 1.6 3.9 5 1.7 20 0 9")
    (det / "0000.txt").write_text("\n".join(rows) + "\n")
    out = tmp_path / "out"
    rc = main(["track", str(det), str(out), "--preset", "casa", "--report-coasting", "--set",
               "sigma=100000", "--set", "sigma_est_certainty=1e12"])
    cap = capsys.readouterr()
    assert rc == 0, cap.err
    assert "1 track(s) ended where their box left the KITTI file bounds" in cap.out
    seq = read_sequence(out / "0000.txt", check_sizes=False)
    assert len(seq) > 20 and seq.frame.max() < 200          # coasted, then ended
    assert np.all(np.abs(seq.xyz_cam) <= MAX_ABS)
    assert np.all(np.diff(seq.frame) == 1)                  # no gap: cut once, from there on


def test_rows_in_bounds_is_the_writers_own_check(tmp_path):
    from sim.io.kitti import MAX_ABS, rows_in_bounds, write_tracking

    xyz = np.array([[10.0, 0, 0], [MAX_ABS - 1, 0, 0], [MAX_ABS + 10, 0, 0], [np.nan, 0, 0]])
    lwh, yaw, frame = np.ones((4, 3)), np.zeros(4), np.arange(4)
    ok = rows_in_bounds(frame, xyz, lwh, yaw, np.ones(4))
    assert ok.tolist() == [True, True, False, False]
    write_tracking(tmp_path / "a.txt", frame[ok], 0, "Car", xyz[ok], lwh[ok], yaw[ok],
                   score=np.ones(2))
    for bad in np.flatnonzero(~ok):
        with pytest.raises(ValueError, match="KITTI writer: refusing"):
            write_tracking(tmp_path / "b.txt", frame[[bad]], 0, "Car", xyz[[bad]], lwh[[bad]],
                           yaw[[bad]], score=np.ones(1))


# --------------------------------------------------------------------------------------------
# 16. a study seed past int64: refused on load
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("seeds,needles", [
    ("[9223372036854775808]", ["field 'seeds'", "9223372036854775807 (2**63 - 1)"]),
    ("{count: 3, start: 9223372036854775806}", ["field 'seeds.start'",
                                                "<= 9223372036854775805"]),
])
def test_a_study_seed_past_int64_is_refused_on_load(tmp_path, capsys, seeds, needles):
    study = tmp_path / "s.yaml"
    study.write_text(f"name: s\nscenarios: [parked_drift]\nseeds: {seeds}\n"
                     "set: {duration: 1}\n")
    rc, err = cli(["study", study, "--out", tmp_path / "out"], capsys)
    one_line(rc, err, str(study), *needles)
    assert not (tmp_path / "out").exists()


def test_a_scenario_seed_past_int64_is_refused(tmp_path, capsys):
    rc, err = cli(["run", "parked_drift", "--seed", str(2**63), "--set", "duration=1", "--out",
                   tmp_path / "r", "--quiet"], capsys)
    one_line(rc, err, "seed", "9223372036854775807")
    assert not (tmp_path / "r").exists()


# --------------------------------------------------------------------------------------------
# 17. robmot view on a read-only run folder: the default recording is checked up front
# --------------------------------------------------------------------------------------------
@needs_unshare
def test_view_on_a_read_only_run_folder_is_one_line(tmp_path, capsys):
    run = tmp_path / "run"
    assert main(["run", "parked_drift", "--set", "duration=1", "--out", str(run), "--quiet"]) == 0
    capsys.readouterr()
    before = entries(run)
    p = run_in_namespace(f"mount --bind {run} {run} && mount -o remount,bind,ro {run} {run}",
                         ["view", run])
    one_line(p.returncode, err_lines(p), f"{run / 'recording.rrd'}", "read-only file system")
    assert "Traceback" not in p.stderr and entries(run) == before


# --------------------------------------------------------------------------------------------
# 18. a profile's clutter rate past its resource bound: refused on load
# --------------------------------------------------------------------------------------------
def test_a_profile_with_a_million_clutter_boxes_a_frame_is_refused_on_load(tmp_path, capsys):
    from sim.sensor.config import MAX_FALSE_PER_FRAME
    from sim.sensor.fitted import read_profile

    text = (REPO / "data" / "profiles" / "casa.yaml").read_text()
    assert "clutter_per_frame: 8.26756" in text
    prof = tmp_path / "p.yaml"
    prof.write_text(text.replace("clutter_per_frame: 8.26756", "clutter_per_frame: 1.0e+6"))
    with pytest.raises(ConfigError, match=r"false_boxes\.clutter_per_frame': expected a number "
                                          rf"<= {MAX_FALSE_PER_FRAME}"):
        read_profile(prof)
    rc, err = cli(["run", "parked_drift", "--set", f"noise.profile={prof}", "--set",
                   "duration=1", "--out", tmp_path / "r", "--quiet"], capsys)
    one_line(rc, err, str(prof), "false_boxes.clutter_per_frame", f"<= {MAX_FALSE_PER_FRAME}")
    assert not (tmp_path / "r").exists()


# --------------------------------------------------------------------------------------------
# 28. preset files: 1e-3 is a number; a number past ±1e6 names the bound
# --------------------------------------------------------------------------------------------
def test_a_preset_file_value_written_1e_minus_3_is_the_number(tmp_path):
    from sim.trackers.preset_file import read_preset_file

    f = tmp_path / "p.yaml"
    f.write_text("preset: casa\nset:\n  dt_var_x: 1e-3\n  dt_var_y: 2E-2\n")
    cfg = read_preset_file(f).config
    assert cfg.dt_var_x == 0.001 and cfg.dt_var_y == 0.02


@pytest.mark.parametrize("line,expected", [
    ("sigma: 1.0e+300", "expected a number within ±1e+06, got 1e+300"),
    ("sigma: '3.5'", "expected a number, got '3.5'"),          # a quoted string stays one
    ("sigma: abc", "expected a number, got 'abc'"),
    ("baseline_max_age: 2.5", "expected an integer, got 2.5"),
    ("use_dt_noise: 1e-3", "expected true or false"),
])
def test_preset_file_number_errors_name_the_reason(tmp_path, line, expected):
    from sim.trackers.preset_file import read_preset_file

    f = tmp_path / "p.yaml"
    f.write_text(f"preset: casa\nset:\n  {line}\n")
    with pytest.raises(ConfigError, match="set.") as exc:
        read_preset_file(f)
    assert expected in str(exc.value) and str(f) in str(exc.value)


# --------------------------------------------------------------------------------------------
# 29. errors before the work, naming the user's path
# --------------------------------------------------------------------------------------------
def test_sim_to_real_refuses_the_same_out_and_work_folder_up_front(tmp_path, capsys):
    x = tmp_path / "X"
    for work in (x, x / "work"):
        rc, err = cli(["sim-to-real", "--detectors", "casa", "--seeds", "2", "--out", x,
                       "--work", work], capsys)
        one_line(rc, err, str(x), "--work", "separate folders")
    assert list(tmp_path.iterdir()) == []


def test_fit_profile_refuses_a_folder_as_out_before_the_fit(tmp_path, capsys):
    target = tmp_path / "existing_dir.yaml"
    target.mkdir()
    (target / "keep.txt").write_text("mine\n")
    rc, err = cli(["fit-profile", "--labels", LABELS, "--detections", CASA, "--split", SEQ,
                   "--out", target], capsys)
    one_line(rc, err, str(target), "must name a file")
    assert entries(tmp_path) == ["existing_dir.yaml", "existing_dir.yaml/keep.txt"]


@needs_unshare
def test_fit_profile_refuses_a_read_only_target_before_the_fit(tmp_path):
    ro = tmp_path / "ro"
    ro.mkdir()
    p = run_in_namespace(f"mount --bind {ro} {ro} && mount -o remount,bind,ro {ro} {ro}",
                         ["fit-profile", "--labels", LABELS, "--detections", CASA, "--split",
                          SEQ, "--out", ro / "p.yaml"])
    one_line(p.returncode, err_lines(p), f"{ro / 'p.yaml'}", "read-only file system")
    assert "fitted" not in p.stdout and list(ro.iterdir()) == []


@needs_unshare
def test_tune_on_a_full_disk_names_the_file(tmp_path):
    full = tmp_path / "full"
    full.mkdir()
    p = run_in_namespace(f"mount -t tmpfs -o size=8k tmpfs {full}",
                         _tune_argv(full / "t.yaml", 6))
    line = one_line(p.returncode, err_lines(p), "No space left on device")
    assert line.startswith(f"robmot tune: error: {full}/t."), line


def test_an_atomic_write_error_names_the_target_not_the_temporary(tmp_path):
    import errno

    from sim.io.files import atomic_file

    target = tmp_path / "out.yaml"
    with pytest.raises(OSError) as exc:
        with atomic_file(target) as fh:
            fh.write(b"half")
            raise OSError(errno.ENOSPC, "No space left on device")   # as write() raises it
    assert exc.value.filename == str(target) and exc.value.errno == errno.ENOSPC
    assert list(tmp_path.iterdir()) == []


# --------------------------------------------------------------------------------------------
# 30. tune's progress uses one trial numbering; --range FIELD is reported as --range
# --------------------------------------------------------------------------------------------
def test_tune_progress_numbers_trials_as_the_summary_does(tmp_path):
    p = subprocess.run([sys.executable, "-c", CLI, *map(str, _tune_argv(tmp_path / "t.yaml", 3)
                                                        [:-1])],
                       cwd=REPO, capture_output=True, text=True, timeout=600,
                       env={**os.environ, "PYTHONPATH": str(REPO)})
    assert p.returncode == 0, p.stderr
    lines = [ln.split() for ln in p.stderr.splitlines() if " done  trial " in ln]
    assert [ln[0] for ln in lines] == ["1/3", "2/3", "3/3"]
    assert [ln[3] for ln in lines] == ["0", "1", "2"]       # Optuna's numbers, as the summary
    best = [ln[ln.index("(trial") + 1].rstrip(")") for ln in lines][-1]
    assert f"(trial {best})" in p.stdout


@pytest.mark.parametrize("flag,value", [("--range", "nope=1:2"), ("--fields", "nope")])
def test_an_unknown_field_is_reported_under_the_flag_that_named_it(tmp_path, capsys, flag,
                                                                   value):
    rc, err = cli(_tune_argv(tmp_path / "t.yaml", 2) + [flag, value], capsys)
    msg = one_line(rc, err, f"{flag} nope: not a TrackerConfig field")
    other = "--fields" if flag == "--range" else "--range"
    assert other not in msg and list(tmp_path.iterdir()) == []
