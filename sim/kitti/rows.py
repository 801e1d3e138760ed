"""Row by row: does a tracker write the same rows as a reference tracker?

Both folders hold KITTI tracking results, one ``NNNN.txt`` (or ``.txt.gz``) per sequence. A row
of ours and a reference row are the same row when they are in the same frame and their
camera-frame locations (the ``x y z`` columns) agree within `tol` in every coordinate; rows
are paired one to one (nearest first). Track ids are arbitrary labels, so they are compared
through a one-to-one mapping per sequence: each reference id is mapped to the id of ours it
shares the most matched rows with, one-to-one (a maximum-weight bipartite matching), and a
matched row whose pair of ids is not in that mapping is an id conflict. Two outputs agree row
by row when no row is missing, none is extra and none conflicts.

The default tolerance, 2e-3 m, is above the rounding of a C++ stream's 6 significant digits
(5e-4 m at 100 m) and far below any two cars' distance.

    from sim.kitti.rows import compare_folders
    result = compare_folders("out/robmot-code-second", "data/kitti/reference/authors-cpp/second")
    print(result.line())                # all sequences; result.sequences: one per sequence

``python -m sim.kitti.rows OURS REF`` prints the same, sequence by sequence.
"""
from __future__ import annotations

import argparse
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from robmot.assignment import greedy_pairs
from sim.base.errors import UserError
from sim.io.kitti import KittiSequence, read_sequence, sequence_files, sequence_name

TOLERANCE = 2e-3       # [m] per camera-frame coordinate
BOX_TOLERANCE = 0.5    # [px] per 2D box coordinate


@dataclass(frozen=True)
class RowAgreement:
    """Row counts of one sequence (or, summed, of a folder).

    reference, ours: rows in each output; matched: rows paired by frame and centre; conflicts:
    matched rows whose ids disagree with the one-to-one id mapping; boxes_differ: matched rows
    whose 2D boxes differ by more than the box tolerance in a coordinate."""

    name: str
    reference: int
    ours: int
    matched: int
    conflicts: int
    boxes_differ: int

    @property
    def missing(self) -> int:
        """Reference rows we do not write."""
        return self.reference - self.matched

    @property
    def extra(self) -> int:
        """Rows we write that the reference does not."""
        return self.ours - self.matched

    @property
    def identical(self) -> bool:
        """Every reference row written, no other row, ids one to one."""
        return self.missing == 0 and self.extra == 0 and self.conflicts == 0

    def __add__(self, other: RowAgreement) -> RowAgreement:
        return RowAgreement("all", self.reference + other.reference, self.ours + other.ours,
                            self.matched + other.matched, self.conflicts + other.conflicts,
                            self.boxes_differ + other.boxes_differ)

    def line(self) -> str:
        from sim.metrics.units import to_percent  # start-up: sim.metrics loads numba

        def pct(n: int, d: int) -> str:
            return f" ({to_percent(n / d):.2f} %)" if d else ""

        return (
            f"{self.name}: {self.reference} reference rows, {self.ours} ours; "
            f"{self.matched} matched, {self.missing} missing{pct(self.missing, self.reference)}, "
            f"{self.extra} extra{pct(self.extra, self.reference)}, {self.conflicts} with "
            f"conflicting ids, {self.boxes_differ} with another 2D box"
        )


@dataclass(frozen=True)
class RowComparison:
    """Per sequence and in total (`total`, named "all")."""

    sequences: tuple[RowAgreement, ...]

    @property
    def total(self) -> RowAgreement:
        out = RowAgreement("all", 0, 0, 0, 0, 0)
        for s in self.sequences:
            out = out + s
        return out

    @property
    def identical(self) -> bool:
        return self.total.identical

    def line(self) -> str:
        return self.total.line()

    def table(self) -> str:
        return "\n".join([s.line() for s in self.sequences] + [self.line()])


@dataclass(frozen=True, eq=False)
class RowMatch:
    """The pairing of one sequence's rows, as indices into the two sequences' rows.

    ours, ref (P,): matched pairs; conflict (P,): the pair's ids are not mapped to each other;
    missing: reference rows without a pair; extra: our rows without a pair;
    id_map: (reference id, our id) pairs of the one-to-one mapping, (N,2)."""

    ours: np.ndarray
    ref: np.ndarray
    conflict: np.ndarray
    missing: np.ndarray
    extra: np.ndarray
    id_map: np.ndarray


# ----------------------------------------------------------------------------------------
def match_rows(ours: KittiSequence, ref: KittiSequence, tol: float = TOLERANCE) -> RowMatch:
    """Pair the rows of two outputs of one sequence (see the module docstring)."""
    oi, ri = _pair_rows(ours.frame, ours.xyz_cam, ref.frame, ref.xyz_cam, tol)
    id_map = _id_mapping(ref.track_id[ri], ours.track_id[oi])
    mapped = set(map(tuple, id_map.tolist()))
    conflict = np.fromiter(
        (
            (r, o) not in mapped
            for r, o in zip(ref.track_id[ri].tolist(), ours.track_id[oi].tolist(), strict=False)
        ),
        dtype=bool,
        count=ri.size,
    )
    missing = np.setdiff1d(np.arange(len(ref)), ri)
    extra = np.setdiff1d(np.arange(len(ours)), oi)
    return RowMatch(oi, ri, conflict, missing, extra, id_map)


def compare_sequence(ours: KittiSequence, ref: KittiSequence, name: str = "",
                     tol: float = TOLERANCE, box_tol: float = BOX_TOLERANCE) -> RowAgreement:
    """The row counts of one sequence."""
    m = match_rows(ours, ref, tol)
    box = np.abs(ours.bbox2d[m.ours] - ref.bbox2d[m.ref]).max(axis=1, initial=0.0) > box_tol
    return RowAgreement(name or sequence_name(ref.path), len(ref), len(ours), int(m.ours.size),
                        int(m.conflict.sum()), int(box.sum()))


def compare_folders(ours_dir: str | Path, ref_dir: str | Path, tol: float = TOLERANCE,
                    box_tol: float = BOX_TOLERANCE,
                    sequences: Iterable[str] | None = None) -> RowComparison:
    """Every sequence of either folder (a sequence one folder lacks counts as empty there),
    or only those named in `sequences`."""
    ours = {sequence_name(p): p for p in sequence_files(ours_dir, "tracking results")}
    ref = {sequence_name(p): p for p in sequence_files(ref_dir, "reference")}
    names = sorted(set(ours) | set(ref)) if sequences is None else sorted(sequences)
    out = []
    for name in names:
        a, b = (_read(d.get(name)) for d in (ours, ref))
        out.append(compare_sequence(a, b, name, tol, box_tol))
    return RowComparison(tuple(out))


def _read(path: str | Path | None) -> KittiSequence:
    if path is None:
        return KittiSequence.empty("")
    seq = read_sequence(path, check_sizes=False)
    if len(seq) and seq.layout != "tracking":
        raise UserError(f"{path}: expected tracking results (a track id column), got detections")
    return seq


# ----------------------------------------------------------------------------------------
def _pair_rows(fa: np.ndarray, xa: np.ndarray, fb: np.ndarray, xb: np.ndarray,
               tol: float) -> tuple[np.ndarray, np.ndarray]:
    """One-to-one pairs (ia, ib) of rows in the same frame whose locations agree within tol
    in every coordinate; the nearest pairs first when a row has several candidates."""
    oa, ob = np.argsort(fa, kind="stable"), np.argsort(fb, kind="stable")
    fa_s, fb_s = fa[oa], fb[ob]
    frames = np.intersect1d(fa_s, fb_s)
    a0, a1 = np.searchsorted(fa_s, frames), np.searchsorted(fa_s, frames, "right")
    b0, b1 = np.searchsorted(fb_s, frames), np.searchsorted(fb_s, frames, "right")
    na, nb = a1 - a0, b1 - b0
    npairs = na * nb
    # every (a, b) pair of every shared frame, without a Python loop over frames
    k = np.repeat(np.arange(frames.size), npairs)
    p = np.arange(int(npairs.sum())) - np.repeat(np.cumsum(npairs) - npairs, npairs)
    ia = oa[a0[k] + p // np.maximum(nb[k], 1)]
    ib = ob[b0[k] + p % np.maximum(nb[k], 1)]
    err = np.abs(xa[ia] - xb[ib]).max(axis=1, initial=0.0)
    ok = err <= tol
    ia, ib, err = ia[ok], ib[ok], err[ok]
    # rows with exactly one candidate pair each need no choice
    ua = np.bincount(ia, minlength=fa.size)[ia] == 1
    ub = np.bincount(ib, minlength=fb.size)[ib] == 1
    sure = ua & ub
    pa, pb = [ia[sure]], [ib[sure]]
    if not sure.all():          # the rest nearest first (rare: rows a tolerance apart)
        rest = np.flatnonzero(~sure)
        ra, rb = greedy_pairs(ia[rest], ib[rest], err[rest])
        pa.append(ra)
        pb.append(rb)
    ia, ib = np.concatenate(pa), np.concatenate(pb)
    order = np.argsort(ib, kind="stable")
    return ia[order].astype(np.intp), ib[order].astype(np.intp)


def _id_mapping(ref_ids: np.ndarray, our_ids: np.ndarray) -> np.ndarray:
    """(N,2) one-to-one (reference id, our id) pairs that keep the most matched rows."""
    if ref_ids.size == 0:
        return np.zeros((0, 2), dtype=np.int64)
    pairs, counts = np.unique(np.column_stack([ref_ids, our_ids]), axis=0, return_counts=True)
    ru, rinv = np.unique(pairs[:, 0], return_inverse=True)
    ou, oinv = np.unique(pairs[:, 1], return_inverse=True)
    if ru.size == pairs.shape[0] and ou.size == pairs.shape[0]:
        return pairs.astype(np.int64)          # already one to one
    from scipy.optimize import linear_sum_assignment  # start-up: loads scipy.optimize

    w = np.zeros((ru.size, ou.size))
    w[rinv.ravel(), oinv.ravel()] = counts
    r, c = linear_sum_assignment(w, maximize=True)
    keep = w[r, c] > 0
    return np.column_stack([ru[r[keep]], ou[c[keep]]]).astype(np.int64)


# ----------------------------------------------------------------------------------------
def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(
        prog="python -m sim.kitti.rows", description=__doc__.split("\n")[0]
    )
    ap.add_argument("ours", help="folder of our tracking results NNNN.txt(.gz)")
    ap.add_argument("reference", help="folder of the reference tracker's results")
    ap.add_argument("--tol", type=float, default=TOLERANCE,
                    help=f"centre tolerance per camera coordinate [m] (default {TOLERANCE})")
    ap.add_argument("--box-tol", type=float, default=BOX_TOLERANCE,
                    help=f"2D box tolerance per coordinate [px] (default {BOX_TOLERANCE})")
    args = ap.parse_args(argv)
    result = compare_folders(Path(args.ours), Path(args.reference), args.tol, args.box_tol)
    print(result.table())
    return 0 if result.identical else 1


if __name__ == "__main__":
    raise SystemExit(main())
