"""sim.kitti.rows: row-by-row comparison of two tracking outputs (frame + centre, ids one to
one)."""

from __future__ import annotations

import gzip

import numpy as np
import pytest

from sim.io.kitti import read_sequence
from sim.kitti.rows import compare_folders, compare_sequence, main, match_rows


def rows_text(rows) -> str:
    """(frame, id, x, y, z[, box]) -> KITTI tracking lines as the authors' C++ writes them."""
    out = []
    for r in rows:
        f, i, x, y, z = r[:5]
        box = r[5] if len(r) > 5 else (10, 20, 30, 40)
        out.append(f"{f} {i} Car -1 -1 -10 {box[0]} {box[1]} {box[2]} {box[3]} 5 1 -1 "
                   f"{x} {y} {z} -10 0.9 \n")
    return "".join(out)


# two cars over 6 frames, a third from frame 3
BASE = ([(f, 0, 1.0 + 0.5 * f, 1.6, 10.0 + f) for f in range(6)]
        + [(f, 1, -3.0, 1.7, 20.0 - 0.8 * f) for f in range(6)]
        + [(f, 2, 4.0, 1.5, 40.0) for f in range(3, 6)])


def seq(tmp_path, rows, name="0000.txt"):
    p = tmp_path / name
    p.write_text(rows_text(rows))
    return read_sequence(p, check_sizes=False)


def test_identical_and_relabelled_outputs_agree(tmp_path):
    ref = seq(tmp_path, BASE, "ref.txt")
    a = compare_sequence(seq(tmp_path, BASE), ref, "s")
    assert a.identical and (a.reference, a.ours, a.matched) == (15, 15, 15)
    relabel = {0: 7, 1: 3, 2: 0}
    b = compare_sequence(seq(tmp_path, [(f, relabel[i], x, y, z) for f, i, x, y, z in BASE]), ref)
    assert b.identical and b.conflicts == 0
    # 6 significant digits (as a C++ stream prints) still match at 2e-3 m, 1 cm does not
    near = [(f, i, round(x, 3) + 9e-4, y, z) for f, i, x, y, z in BASE]
    assert compare_sequence(seq(tmp_path, near), ref).identical
    far = [(f, i, x + 0.01, y, z) for f, i, x, y, z in BASE]
    c = compare_sequence(seq(tmp_path, far), ref)
    assert (c.matched, c.missing, c.extra) == (0, 15, 15) and not c.identical


def test_missing_extra_and_conflicting_rows(tmp_path):
    ref = seq(tmp_path, BASE, "ref.txt")
    ours = [r for r in BASE if not (r[0] == 4 and r[1] == 1)] + [(2, 9, 8.0, 1.5, 30.0)]
    a = compare_sequence(seq(tmp_path, ours), ref)
    assert (a.missing, a.extra, a.conflicts) == (1, 1, 0) and not a.identical
    # cars 0 and 1 swap ids from frame 4 on: the mapping keeps the 4 + 4 rows before, the
    # 2 + 2 rows after conflict
    swap = [(f, (1 - i) if (f >= 4 and i < 2) else i, x, y, z) for f, i, x, y, z in BASE]
    b = compare_sequence(seq(tmp_path, swap), ref)
    assert (b.missing, b.extra, b.conflicts) == (0, 0, 4) and not b.identical
    m = match_rows(seq(tmp_path, swap), ref)
    assert sorted(map(tuple, m.id_map.tolist())) == [(0, 0), (1, 1), (2, 2)]
    assert set(ref.frame[m.ref[m.conflict]].tolist()) == {4, 5}
    # one id of ours split over two reference tracks: a conflict too (one to one both ways)
    merged = [(f, 0 if i == 2 else i, x, y, z) for f, i, x, y, z in BASE]
    assert compare_sequence(seq(tmp_path, merged), ref).conflicts == 3


def test_rows_a_tolerance_apart_pair_nearest_first(tmp_path):
    ref = seq(tmp_path, [(0, 0, 0.0, 0.0, 10.0), (0, 1, 0.003, 0.0, 10.0)], "ref.txt")
    ours = seq(tmp_path, [(0, 5, 0.0025, 0.0, 10.0), (0, 6, 0.0005, 0.0, 10.0)])
    m = match_rows(ours, ref, tol=2.8e-3)
    assert ours.track_id[m.ours].tolist() == [6, 5] and ref.track_id[m.ref].tolist() == [0, 1]


def test_box_differences_are_counted(tmp_path):
    ref = seq(tmp_path, BASE, "ref.txt")
    other = [(f, i, x, y, z, (10, 20, 31, 40) if f == 2 else (10, 20, 30, 40.4))
             for f, i, x, y, z in BASE]
    a = compare_sequence(seq(tmp_path, other), ref)
    assert (
        a.identical and a.boxes_differ == 2
    )  # frame 2 has two rows; 0.4 px is within the 0.5 px tolerance


def test_folders_gz_and_missing_sequences(tmp_path, capsys):
    (tmp_path / "ref").mkdir()
    (tmp_path / "ours").mkdir()
    for name in ("0001", "0002"):
        (tmp_path / "ref" / f"{name}.txt.gz").write_bytes(gzip.compress(rows_text(BASE).encode()))
    (tmp_path / "ours" / "0001.txt").write_text(rows_text(BASE))
    (tmp_path / "ours" / "0003.txt").write_text(rows_text(BASE[:2]))
    r = compare_folders(tmp_path / "ours", tmp_path / "ref")
    assert [s.name for s in r.sequences] == ["0001", "0002", "0003"]
    assert [s.identical for s in r.sequences] == [True, False, False]
    t = r.total
    assert (t.reference, t.ours, t.matched, t.missing, t.extra) == (30, 17, 15, 15, 2)
    assert not r.identical and r.line().startswith("all: 30 reference rows, 17 ours; 15 matched")
    assert main([str(tmp_path / "ours"), str(tmp_path / "ref")]) == 1
    assert "0002: 15 reference rows, 0 ours" in capsys.readouterr().out
    assert main([str(tmp_path / "ours"), str(tmp_path / "ours")]) == 0


def test_detections_are_not_tracking_results(tmp_path):
    from sim.base.errors import UserError

    (tmp_path / "d").mkdir()
    (tmp_path / "d" / "0000.txt").write_text(
        "0 Car -1 -1 -1.8 296.7 168.5 462.8 293.8 1.9 1.8 4.2 -4.4 1.8 13.2 -2.1 0.5\n")
    with pytest.raises(UserError, match="track id"):
        compare_folders(tmp_path / "d", tmp_path / "d")


def test_empty_sequences():
    from sim.io.kitti import KittiSequence

    e = KittiSequence.empty("")
    a = compare_sequence(e, e, "x")
    assert a.identical and a.line() == ("x: 0 reference rows, 0 ours; 0 matched, 0 missing, "
                                        "0 extra, 0 with conflicting ids, 0 with another 2D box")
    assert np.asarray(match_rows(e, e).id_map).shape == (0, 2)
