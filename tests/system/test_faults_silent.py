"""Fault injection, round two (issue 26): the hang / resource cases 19-23 and the silent-wrong
cases 24-27. Each test names its case. Exit-code cases assert exit 2 and one stderr line;
signal cases check for leftover processes and temporary folders; resource cases measure the
bound they hold (memory of a child process, time of a call).
"""
from __future__ import annotations

import gzip
import os
import shutil
import subprocess
import sys
import zlib
from pathlib import Path

import numpy as np
import pytest

from sim.base.errors import UserError
from sim.cli import main
from sim.io import kitti

REPO = Path(__file__).parents[2]
CASA = REPO / "data" / "kitti" / "detections" / "casa"
CLI = "import sys; from sim.cli import main; sys.exit(main())"


def run_cli(argv, timeout=120, env=None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-c", CLI, *map(str, argv)], cwd=REPO,
                          capture_output=True, text=True, timeout=timeout,
                          env={**os.environ, "PYTHONPATH": str(REPO), **(env or {})})


def cli(argv, capsys):
    rc = main([str(a) for a in argv])
    return rc, capsys.readouterr().err.strip()


# the command, then its own peak RSS (VmHWM of the process after exec: the rusage of a child
# also counts the pages it shared with the test process before exec, hundreds of MB late in
# a long pytest run)
CLI_HWM = ("import os, sys\nfrom sim.cli import main\ntry:\n    rc = main()\nfinally:\n"
           "    hwm = next(ln for ln in open('/proc/self/status') if ln.startswith('VmHWM'))\n"
           "    open(os.environ['ROBMOT_TEST_HWM'], 'w').write(hwm.split()[1])\nsys.exit(rc)")


def cli_with_peak_rss(argv, tmp_path: Path) -> tuple[int, str, float]:
    """(exit code, stderr, peak RSS in MiB) of the command in a child process of its own."""
    err, hwm = tmp_path / "stderr.txt", tmp_path / "hwm.txt"
    with open(err, "w") as fh:
        proc = subprocess.run([sys.executable, "-c", CLI_HWM, *map(str, argv)], cwd=REPO,
                              stdout=subprocess.DEVNULL, stderr=fh,
                              env={**os.environ, "PYTHONPATH": str(REPO),
                                   "ROBMOT_TEST_HWM": str(hwm)})
    return proc.returncode, err.read_text().strip(), int(hwm.read_text()) / 1024


def one_line_exit_2(rc: int, err: str) -> str:
    assert rc == 2, err
    assert err and "\n" not in err and "Traceback" not in err, err
    return err


# --------------------------------------------------------------------------------------------
# 22. a gzip bomb is refused before its bytes are held; 26. an empty .txt.gz is not gzip
# --------------------------------------------------------------------------------------------
def _zeros_gzip(path: Path, mib: int) -> Path:
    c = zlib.compressobj(1, zlib.DEFLATED, 16 + zlib.MAX_WBITS)
    block = b"\0" * (1 << 20)
    path.write_bytes(b"".join([c.compress(block) for _ in range(mib)] + [c.flush()]))
    return path


def test_a_gzip_bomb_is_refused_in_bounded_memory(tmp_path):                       # 22
    det = tmp_path / "det"
    det.mkdir()
    _zeros_gzip(det / "0000.txt.gz", 400)          # 400 MiB of zeros, 0.4 MB gzipped
    rc, err, peak_mib = cli_with_peak_rss(["track", det, tmp_path / "out", "--preset", "casa"],
                                          tmp_path)
    err = one_line_exit_2(rc, err)
    assert "0000.txt.gz: cannot read: more than 256 MiB decompressed" in err
    # before: 818-854 MB; now the import footprint (about 70 MB) and one 16 MiB piece
    assert peak_mib < 200, peak_mib
    assert not (tmp_path / "out").exists()


def test_the_decompressed_bound_is_exact_and_multi_member_gzip_reads(tmp_path, monkeypatch):
    from sim.io.kitti import layout

    monkeypatch.setattr(layout, "MAX_FILE_BYTES", 1000)
    ok = tmp_path / "ok.txt.gz"
    ok.write_bytes(gzip.compress(b"a" * 600) + gzip.compress(b"b" * 400))
    assert kitti.read_bytes(ok) == b"a" * 600 + b"b" * 400
    ok.write_bytes(gzip.compress(b"a" * 600) + gzip.compress(b"b" * 401))
    with pytest.raises(UserError, match="ok.txt.gz: cannot read: more than"):
        kitti.read_bytes(ok)
    plain = tmp_path / "plain.txt"
    plain.write_bytes(b"x" * 1001)
    with pytest.raises(UserError, match="plain.txt: cannot read: more than"):
        kitti.read_bytes(plain)


def test_an_empty_txt_gz_is_an_error_not_an_empty_sequence(tmp_path, capsys):      # 26
    det = tmp_path / "det"
    det.mkdir()
    shutil.copyfile(CASA / "0001.txt.gz", det / "0001.txt.gz")
    (det / "0002.txt.gz").write_bytes(b"")
    rc, err = cli(["track", det, tmp_path / "out", "--preset", "casa"], capsys)
    assert "0002.txt.gz: cannot read: not a gzip file (empty" in one_line_exit_2(rc, err)
    assert not (tmp_path / "out").exists()
    (det / "0002.txt").write_bytes(b"")            # an empty plain file is still no boxes
    (det / "0002.txt.gz").unlink()
    assert main(["track", str(det), str(tmp_path / "out"), "--preset", "casa"]) == 0


# --------------------------------------------------------------------------------------------
# 21. pool workers die with a SIGKILLed driver: one helper (sim.base.pool) for every pool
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


def _wait_for(pred, timeout: float, step: float = 0.05):
    import time

    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        got = pred()
        if got:
            return got
        time.sleep(step)
    return None


def _sigkill_driver_and_check_workers(cmd, tmp_path, n_workers=2) -> None:
    import signal

    tmp = tmp_path / "tmp"             # the driver's and its workers' temporary files
    tmp.mkdir()
    proc = subprocess.Popen(cmd, cwd=REPO, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True,
                            env={**os.environ, "PYTHONPATH": str(REPO), "TMPDIR": str(tmp),
                                 "ROBMOT_CACHE": str(tmp_path / "cache")})
    try:
        kids = _wait_for(lambda: [k for k in _children(proc.pid) if _running(k)]
                         if len([k for k in _children(proc.pid) if _running(k)]) >= n_workers
                         else None, timeout=90)
        assert kids, "the pool never started: " + (proc.stderr.read().decode()
                                                   if proc.poll() is not None else "")
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=30)
        survivors = _wait_for(lambda: not any(_running(k) for k in kids), timeout=5)
        assert survivors, [k for k in kids if _running(k)]
        # nothing writes on: what is in the temporary folder now stays as it is
        before = sorted(str(p.relative_to(tmp)) for p in tmp.rglob("*"))
        import time
        time.sleep(1.0)
        assert sorted(str(p.relative_to(tmp)) for p in tmp.rglob("*")) == before
    finally:
        try:
            os.killpg(proc.pid, signal.SIGKILL)     # whatever is left of this test's group
        except ProcessLookupError:
            pass
        proc.wait()


def test_sigkill_to_the_regress_driver_ends_its_workers(tmp_path):                   # 21
    # before: both workers ran on (67 s later they still wrote into the dead driver's files)
    _sigkill_driver_and_check_workers(
        [sys.executable, "-c", CLI, "regress", "--workers", "2", "--quiet"], tmp_path)


def test_sigkill_to_a_worker_pool_driver_ends_its_workers(tmp_path):                 # 21
    # what reproduce, sim-to-real, range_dt and tune-online run their jobs on
    code = ("import time\nfrom sim.base.pool import worker_pool\n"
            "with worker_pool(2) as pool:\n"
            "    list(pool.map(time.sleep, [60] * 4))\n")
    _sigkill_driver_and_check_workers([sys.executable, "-c", code], tmp_path)


def test_an_exception_in_the_driver_kills_the_pool_at_once():                       # 21
    import time

    from sim.base.pool import worker_pool

    t0 = time.monotonic()
    with pytest.raises(KeyboardInterrupt):
        with worker_pool(2) as pool:
            futs = [pool.submit(time.sleep, 30) for _ in range(4)]
            _wait_for(lambda: len([f for f in futs if f.running()]) >= 2, timeout=30)
            procs = list(pool._processes.values())
            raise KeyboardInterrupt
    assert time.monotonic() - t0 < 20
    assert _wait_for(lambda: not any(p.is_alive() for p in procs), timeout=5)


def test_every_process_pool_of_the_testbed_starts_through_sim_pool():               # 21
    import ast

    offenders = []
    for path in sorted((REPO / "sim").rglob("*.py")):
        if path.relative_to(REPO).as_posix() == "sim/base/pool.py":      # the one place
            continue
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Call):
                name = getattr(node.func, "id", None) or getattr(node.func, "attr", None)
                if name in ("ProcessPoolExecutor", "Pool", "Process"):
                    offenders.append(f"{path.relative_to(REPO)}:{node.lineno}")
    assert offenders == []


# --------------------------------------------------------------------------------------------
# 25. robmot calibrate: a NaN score bound and an unknown type are refused up front
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("flags,message", [
    (["--min-score", "nan"], "--min-score: expected a finite score, got nan"),   # was ignored
    (["--min-score=-inf"], "--min-score: expected a finite score, got -inf"),
    (["--types", "Nope"], "--types: 'Nope' is not a KITTI object type (expected some of Car"),
    (["--types", "Car,Nope"], "--types: 'Nope' is not a KITTI object type"),
    (["--gate", "inf"], "--gate: expected a finite distance > 0 m, got inf"),
])
def test_calibrate_refuses_bad_bounds_and_types_before_reading(tmp_path, capsys, flags, message):
    import time

    t0 = time.perf_counter()
    rc, err = cli(["calibrate", "--truth", REPO / "data" / "kitti" / "label_02",
                   "--detections", CASA, *flags], capsys)
    assert message in one_line_exit_2(rc, err)
    assert time.perf_counter() - t0 < 1.0             # up front: no file was read


def test_calibrate_with_a_real_type_and_score_still_estimates(capsys):
    rc = main(["calibrate", "--truth", str(REPO / "data" / "kitti" / "label_02"),
               "--detections", str(CASA), "--split", "0001", "--types", "Car,Van",
               "--min-score", "5"])
    out = capsys.readouterr().out
    assert rc == 0 and "dt_var_x:" in out and "types Car,Van" in out


# --------------------------------------------------------------------------------------------
# 24. a degenerate P2 is refused where a projection needs it
# --------------------------------------------------------------------------------------------
def _calib_with_p2(folder: Path, p2: str) -> Path:
    folder.mkdir(parents=True)
    text = (REPO / "data" / "kitti" / "calib" / "0001.txt").read_text().splitlines()
    (folder / "0001.txt").write_text("\n".join(f"P2: {p2}" if ln.startswith("P2:") else ln
                                               for ln in text) + "\n")
    return folder


@pytest.mark.parametrize("p2", [" ".join(["0"] * 12),
                                "721 0 609 44 0 721 172 0 0 0 0 0",          # no depth row
                                "721 0 609 44 721 0 609 0 0 0 1 0"])          # rank 2
def test_a_degenerate_p2_is_refused_by_robmot_code(tmp_path, capsys, p2):
    det = tmp_path / "det"
    det.mkdir()
    shutil.copyfile(CASA / "0001.txt.gz", det / "0001.txt.gz")
    calib = _calib_with_p2(tmp_path / "calib", p2)
    rc, err = cli(["track", det, tmp_path / "out", "--preset", "casa", "--tracker",
                   "robmot-code", "--calib", calib], capsys)
    err = one_line_exit_2(rc, err)         # before: exit 0 and 0 rows written
    assert err.startswith(f"robmot track: error: {calib / '0001.txt'}: 'P2': ")
    assert "--box2d projected and --output-rule code" in err
    assert not (tmp_path / "out").exists()
    # the detector's own 2D boxes need no P2: the same files track
    assert main(["track", str(det), str(tmp_path / "out"), "--preset", "casa", "--calib",
                 str(calib)]) == 0
    assert len((tmp_path / "out" / "0001.txt").read_text().splitlines()) > 1000


def test_the_vendored_p2_projects_and_a_replay_refuses_a_degenerate_one(tmp_path):
    from sim.io.kitti import read_calib
    from sim.truth.kitti import KittiSource

    good = read_calib(REPO / "data" / "kitti" / "calib" / "0001.txt")
    assert good.p2_problem() is None and good.require_p2("x") is good.P2
    bad = read_calib(_calib_with_p2(tmp_path / "calib", " ".join(["0"] * 12)) / "0001.txt")
    assert "rank 0" in bad.p2_problem()
    with pytest.raises(UserError, match=r"0001\.txt: 'P2': .*a KITTI replay needs it"):
        KittiSource("0001", REPO / "data" / "kitti" / "label_02", tmp_path / "calib", None)


# --------------------------------------------------------------------------------------------
# 27. robmot eval says which sequences had no file and how they were counted; the documented
#     command prints the documented number
# --------------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def casa_val_tracks(tmp_path_factory):
    from sim.kitti.splits import VAL

    det = tmp_path_factory.mktemp("casa_det")
    for s in VAL:
        if (CASA / f"{s}.txt.gz").exists():
            shutil.copyfile(CASA / f"{s}.txt.gz", det / f"{s}.txt.gz")
    out = tmp_path_factory.mktemp("casa_runs") / "casa"
    assert main(["track", str(det), str(out), "--preset", "casa", "--calib",
                 str(REPO / "data" / "kitti" / "calib")]) == 0
    return out


def _combined_hota(stdout: str) -> str:
    return next(ln.split()[1] for ln in stdout.splitlines() if ln.startswith("combined"))


def test_eval_of_casa_prints_the_readmes_hota_and_names_the_missing_sequence(casa_val_tracks,
                                                                             capsys):
    assert main(["eval", str(casa_val_tracks), "--no-by-range"]) == 0
    cap = capsys.readouterr()
    assert _combined_hota(cap.out) == "76.51"          # README; before: 72.78
    assert "10 of 11 sequences of split val" in cap.out
    assert "no tracks file for 0019: not scored" in cap.out
    assert "0019: not scored" in cap.err
    readme = (REPO / "README.md").read_text()
    assert "| CasA | 76.51 / 78.33 / 0 |" in readme


def test_eval_missing_empty_scores_the_missing_sequence_as_all_misses(casa_val_tracks, capsys):
    import json

    assert main(["eval", str(casa_val_tracks), "--no-by-range", "--missing", "empty"]) == 0
    cap = capsys.readouterr()
    assert _combined_hota(cap.out) == "72.78"
    assert "no tracks file for 0019: scored as empty (all misses)" in cap.out
    assert main(["eval", str(casa_val_tracks), "--no-by-range", "--json"]) == 0
    res = json.loads(capsys.readouterr().out)
    assert res["missing"] == ["0019"] and res["missing_scored_as"] == "not scored"
    assert "0019" not in res["sequences"] and len(res["sequences"]) == 10


def test_eval_with_no_file_of_the_split_is_one_line(tmp_path, capsys):
    (tmp_path / "t").mkdir()
    shutil.copyfile(CASA / "0000.txt.gz", tmp_path / "t" / "0000.txt.gz")   # not in val
    rc, err = cli(["eval", tmp_path / "t", "--no-by-range"], capsys)
    assert "no tracks file for any sequence to score" in one_line_exit_2(rc, err).splitlines()[-1]


# --------------------------------------------------------------------------------------------
# 19. robmot eval on many ids: Identity exact without its cubic assignment; HOTA's dense
#     matrices bounded up front
# --------------------------------------------------------------------------------------------
def _random_sequence(rng, G, T, F, density=0.3):
    gts, trs, sims = [], [], []
    for _ in range(F):
        g = np.sort(rng.choice(G, rng.integers(0, G + 1), replace=False))
        t = np.sort(rng.choice(T, rng.integers(0, T + 1), replace=False))
        s = rng.random((g.size, t.size)) * (rng.random((g.size, t.size)) < density)
        gts.append(g), trs.append(t), sims.append(s)
    return dict(num_gt_ids=G, num_tracker_ids=T, num_gt_dets=sum(x.size for x in gts),
                num_tracker_dets=sum(x.size for x in trs), gt_ids=gts, tracker_ids=trs,
                similarity_scores=sims)


def test_the_exact_identity_equals_trackevals_on_random_sequences():                 # 19
    from trackeval.metrics import Identity

    from sim.metrics.identity import identity_metric

    cfg = {"THRESHOLD": 0.5, "PRINT_CONFIG": False}
    ours, theirs = identity_metric(dict(cfg)), Identity(dict(cfg))
    assert ours.get_name() == "Identity"
    rng = np.random.default_rng(7)
    for trial in range(150):
        data = _random_sequence(rng, int(rng.integers(1, 15)), int(rng.integers(1, 25)),
                                int(rng.integers(1, 30)), density=[0.05, 0.3, 0.9][trial % 3])
        a, b = theirs.eval_sequence(data), ours.eval_sequence(data)
        assert a.keys() == b.keys()
        for k in a:
            assert (a[k] == b[k]) or (np.isnan(a[k]) and np.isnan(b[k])), (trial, k, a, b)
            assert type(a[k]) is type(b[k])


def test_identity_on_1700_label_and_6800_track_ids_takes_a_moment():                # 19
    import time

    from sim.metrics.identity import identity_counts

    # the files: 100 frames, 17 label ids and 68 track ids a frame, each id one frame,
    # four tracks overlapping each label box (before: TrackEval's 8,500² assignment, 335 s)
    rng = np.random.default_rng(0)
    gts, trs, sims = [], [], []
    for f in range(100):
        gts.append(np.arange(17) + 17 * f)
        trs.append(np.arange(68) + 68 * f)
        s = np.zeros((17, 68))
        for k in range(17):
            s[k, 4 * k:4 * k + 4] = rng.uniform(0.3, 1.0, 4)
        sims.append(s)
    data = dict(num_gt_ids=1700, num_tracker_ids=6800, num_gt_dets=1700, num_tracker_dets=6800,
                gt_ids=gts, tracker_ids=trs, similarity_scores=sims)
    t0 = time.perf_counter()
    idtp, idfn, idfp = identity_counts(data, 0.5)
    assert time.perf_counter() - t0 < 5.0
    matchable = sum(int((s >= 0.5).any(axis=1).sum()) for s in sims)
    assert idtp == matchable and idfn == 1700 - idtp and idfp == 6800 - idtp


def test_too_many_id_pairs_are_refused_before_trackeval_with_the_cost(tmp_path, capsys,
                                                                     monkeypatch):      # 19
    from sim.kitti import evaluate as ev

    ref = REPO / "data" / "kitti" / "reference" / "authors-cpp" / "casa"
    (tmp_path / "t").mkdir()
    shutil.copyfile(ref / "0001.txt.gz", tmp_path / "t" / "0001.txt.gz")
    monkeypatch.setattr(ev, "MAX_ID_PAIRS", 1000)
    rc, err = cli(["eval", tmp_path / "t", "--split", "0001", "--no-by-range"], capsys)
    err = one_line_exit_2(rc, err)
    assert f"{tmp_path / 't' / '0001.txt.gz'}: " in err
    assert "id pairs, more than the 1,000 scored per sequence (TrackEval's HOTA would hold" in err
    monkeypatch.setattr(ev, "MAX_ID_PAIRS", 1 << 24)
    assert main(["eval", str(tmp_path / "t"), "--split", "0001", "--no-by-range"]) == 0


# --------------------------------------------------------------------------------------------
# 20. false-box rates within the ±1e6 bounds: what a run can hold is said up front
# --------------------------------------------------------------------------------------------
@pytest.mark.parametrize("override,field,message", [
    # before: OOM-killed after 53 s
    ("noise.clutter_rate=900000", "noise.clutter_rate", "at most 5,000 false boxes a frame"),
    ("noise.ghost_birth_rate=1000", "noise.ghost_birth_rate",
     "at most 5,000 false boxes a frame (births x ghost_lifetime"),
])
def test_false_box_rates_past_what_a_frame_holds_are_refused_at_once(tmp_path, override, field,
                                                                     message):
    import time

    t0 = time.perf_counter()
    p = run_cli(["run", "ghost_storm", "--set", override, "--out", tmp_path / "o", "--quiet"])
    err = one_line_exit_2(p.returncode, p.stderr.strip())
    assert f"field '{field}': expected {message}" in err
    assert time.perf_counter() - t0 < 30 and not (tmp_path / "o").exists()


def test_false_boxes_past_what_a_run_holds_are_refused_at_once(tmp_path, capsys):          # 20
    rc, err = cli(["run", "ghost_storm", "--set", "noise.clutter_rate=4000", "--set",
                   "duration=1000", "--out", tmp_path / "o"], capsys)
    err = one_line_exit_2(rc, err)
    assert "field 'noise.clutter_rate': expected at most 20,000,000 false boxes a run" in err
    assert "4,000 a frame x 10,000 frames are 40,000,000" in err


def test_a_profile_with_a_ghost_storm_past_the_bound_is_refused(tmp_path, capsys):       # 20
    text = (REPO / "data" / "profiles" / "casa.yaml").read_text()
    assert "  ghost_births_per_frame: 6.66756\n" in text
    prof = tmp_path / "storm.yaml"
    prof.write_text(text.replace("  ghost_births_per_frame: 6.66756\n",
                                 "  ghost_births_per_frame: 1.0e+5\n"))   # before: 170 s, then
    rc, err = cli(["run", "ghost_storm", "--set", f"noise.profile={prof}", "--out",  # Arrow
                   tmp_path / "o"], capsys)                                # capacity error
    err = one_line_exit_2(rc, err)
    assert "ghost_births_per_frame" in err and "expected at most 2,500 (a ghost run lasts" in err
    assert str(prof) in err


def test_rates_inside_the_bounds_still_run(tmp_path):                                     # 20
    from sim.run.scenario import load_scenario

    s = load_scenario("ghost_storm", overrides=["noise.clutter_rate=5000", "duration=2"])
    assert s.noise.clutter_rate == 5000
