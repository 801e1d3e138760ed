"""The official KITTI tracking evaluation (Car, 2D boxes) of a folder of tracker output files.

Scoring is TrackEval's own: its ``Kitti2DBox`` dataset reads the label and tracker files and
does KITTI's preprocessing (2D-box IoU; Van boxes and label boxes with occlusion > 2 or
truncation > 0 are distractors whose matched tracks are removed; unmatched tracks inside a
DontCare region or under 25 px tall are removed), and its ``HOTA``, ``CLEAR`` and ``Identity``
metric classes score each sequence and combine the sequences (counts summed first). This module
only prepares the folders TrackEval expects (labels and tracks decompressed into a temporary
``label_02/`` and ``<tracker>/data/``, a seqmap of the chosen sequences), checks the tracker files
first so that a bad one is one clear error, and calls ``trackeval.eval.eval_sequence``'s steps.
TrackEval sizes its id tables by the largest id: a file with an id of 1,000,000 or more
(PLAIN_ID_BOUND; up to 2**63 - 1 is valid) reaches it with its ids remapped to 0..n-1, which
changes no score; and a sequence with more than 2^24 label id x track id pairs (MAX_ID_PAIRS:
HOTA's dense tables, ~2.5 GB; e.g. 84,000 track ids against 200 label ids) is refused up front,
naming the file and both counts (Identity is computed without dense tables:
sim.metrics.identity).

On top, measures the testbed defines where the labels allow them (``Measures``):

- **confirmation latency**: per label track, frames from its first evaluated frame to the first
  frame a reported box matches it (the frame's optimal one-to-one assignment at IoU >= 0.5,
  CLEAR's threshold); label tracks never matched are counted apart;
- **MOTA (HOTA, IDSW) per range bin** 0-30, 30-50, 50-inf m of BEV distance to the LiDAR (the
  paper's Waymo bins): for bin b, label Car boxes outside b become distractors (as Van boxes are),
  and a track box whose own distance is outside b is dropped unless it overlaps a label Car box of
  b at IoU >= 0.5 — a track belongs to its label box's bin, an unmatched one to its own. Then
  TrackEval's preprocessing and metrics as above;
- **id kept after a label gap**: a label track that is not evaluated for >= 10 consecutive frames
  (not labelled, occluded > 2 or truncated) between two evaluated stretches; the gap's id is kept
  when the track id matched at its last matched frame before the gap is the one matched at its
  first matched frame after it.
"""
from __future__ import annotations

import shutil
import tempfile
import warnings
import weakref
from collections.abc import Callable, Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from sim.base.errors import InputFormatError, UserError
from sim.io import vendored
from sim.io.kitti import (
    companion,
    read_bytes,
    read_calib,
    read_sequence,
    read_text,
    sequence_files,
    sequence_name,
    to_lidar,
)
from sim.kitti.splits import label_sequences, resolve_split
from sim.metrics.identity import identity_metric
from sim.metrics.tables import RANGE_BINS, RANGE_EDGES_M, _match
from sim.metrics.trackeval_adapter import summary

if TYPE_CHECKING:
    from sim.io.kitti import KittiSequence, LidarBoxes

CLASS = "car"
_CAR, _VAN = 1, 2              # Kitti2DBox.class_name_to_class_id
GAP_MIN_FRAMES = 10
METRICS = ("HOTA", "CLEAR", "Identity")
GROUPS = ("all",) + RANGE_BINS
TABLE_COLUMNS = ("HOTA", "DetA", "AssA", "LocA", "MOTA", "MOTP", "IDSW", "Frag", "MT", "PT",
                 "ML", "IDF1", "FP", "FN")
BIN_KEYS = ("HOTA", "MOTA", "IDSW", "MT", "FP", "FN", "TP")
_RATES = {"HOTA", "DetA", "AssA", "AssRe", "AssPr", "DetRe", "DetPr", "LocA", "MOTA", "MOTP",
          "IDF1", "IDP", "IDR", "id_kept_after_gap"}
_KEY_STRIDE = 1 << 32          # (frame, id) -> one int64 key
# TrackEval's HOTA holds dense float64 tables of (Car label ids) x (Car track ids) of a
# sequence (one per alpha, and their sums and temporaries): 2^24 id pairs are ~2.5 GB and
# ~25 s (1,700 label ids x 6,800 track ids: 11.6 M pairs, 26 s, 2.5 GB RSS). After the id
# remap (_remap_ids) that is all its memory grows with; a sequence with more pairs is refused
# before TrackEval runs, naming the file and what it would cost. (Identity, the other per-id
# metric, is computed without dense matrices: sim.metrics.identity.)
MAX_ID_PAIRS = 1 << 24
_HOTA_BYTES_PER_PAIR = 19 * 8


class MissingSequenceWarning(UserWarning):
    """A sequence of the split has no file in the tracks folder: scored as empty (all misses)
    or not scored (missing="skip"), as the warning says."""


# how a split sequence with no tracks file is counted (KittiEvaluation.evaluate's `missing`)
MISSING_RULES = {"empty": "scored as empty (all misses)", "skip": "not scored"}


# ----------------------------------------------------------------------------------------
# results

@dataclass
class Counts:
    """Summable counts of the testbed measures (one sequence, or several combined)."""

    label_tracks: int = 0            # label tracks evaluated in at least one frame
    reported_tracks: int = 0         # of those, matched by a reported box at least once
    latency_sum: int = 0             # sum over reported_tracks of the confirmation latency
    latencies: list[Any] = field(default_factory=list)
    gap_episodes: int = 0            # label gaps >= GAP_MIN_FRAMES between evaluated stretches
    gap_matched: int = 0             # of those, with a matched frame before and after
    gap_kept: int = 0                # of those, with the same track id on both sides

    def __iadd__(self, other: Counts) -> Counts:
        for name in ("label_tracks", "reported_tracks", "latency_sum", "gap_episodes",
                     "gap_matched", "gap_kept"):
            setattr(self, name, getattr(self, name) + getattr(other, name))
        self.latencies = self.latencies + other.latencies
        return self

    def summary(self) -> dict[str, Any]:
        lat = np.asarray(self.latencies, dtype=float)
        return {
            "confirm_latency_frames": (float(lat.mean()) if lat.size else None),
            "confirm_latency_median": (float(np.median(lat)) if lat.size else None),
            "label_tracks": self.label_tracks,
            "label_tracks_never_reported": self.label_tracks - self.reported_tracks,
            "gap_episodes": self.gap_episodes,
            "gap_episodes_matched": self.gap_matched,
            "id_kept_after_gap": (self.gap_kept / self.gap_matched if self.gap_matched else None),
        }


@dataclass(frozen=True)
class Scores:
    """Scores of one sequence or of the combination: TrackEval's summary, per range bin, and
    the testbed measures; rates are fractions in [0, 1] (MOTA may be negative)."""

    summary: dict[str, Any]
    by_range: dict[str, Any]
    measures: dict[str, Any]

    def to_dict(self) -> dict[str, Any]:
        return {**self.summary, **self.measures, "by_range": self.by_range}


@dataclass(frozen=True)
class KittiResult:
    tracks: str
    labels: str
    sequences: dict[str, Any]            # name -> Scores
    combined: Scores
    missing: tuple[Any, ...]             # split sequences with no tracks file
    missing_rule: str = "empty"    # how they were counted: MISSING_RULES

    def to_dict(self) -> dict[str, Any]:
        return {"tracks": self.tracks, "labels": self.labels, "class": "Car",
                "similarity": "2D box IoU (TrackEval Kitti2DBox)",
                "split": sorted([*self.sequences, *(self.missing if self.missing_rule == "skip"
                                                    else ())]),
                "missing": list(self.missing),
                "missing_scored_as": MISSING_RULES[self.missing_rule],
                "combined": self.combined.to_dict(),
                "sequences": {k: v.to_dict() for k, v in self.sequences.items()}}

    def table(self) -> str:
        """Per-sequence and combined scores as an aligned text table (rates in %)."""
        head = ["seq"] + list(TABLE_COLUMNS)
        rows = [[name] + [_cell(s.summary, c) for c in TABLE_COLUMNS]
                for name, s in self.sequences.items()]
        rows.append(["combined"] + [_cell(self.combined.summary, c) for c in TABLE_COLUMNS])
        widths = [max(len(r[i]) for r in [head] + rows) for i in range(len(head))]
        fmt: Callable[[list[str]], str] = (  # noqa: E731
            lambda r: "  ".join(v.rjust(w) for v, w in zip(r, widths, strict=False)))
        lines = [fmt(head), fmt(["-" * w for w in widths])] + [fmt(r) for r in rows[:-1]]
        lines += [fmt(["-" * w for w in widths]), fmt(rows[-1])]
        m = self.combined.measures
        lat = m["confirm_latency_frames"]
        kept = m["id_kept_after_gap"]
        lines.append("")
        if self.combined.by_range[RANGE_BINS[0]]["MOTA"] is not None:
            lines.append("MOTA by range: " + ", ".join(
                f"{b} m {_cell(self.combined.by_range[b], 'MOTA')}" for b in RANGE_BINS)
                + "   (HOTA " + ", ".join(_cell(self.combined.by_range[b], "HOTA")
                                          for b in RANGE_BINS) + ")")
        lines.append(f"confirmation latency: {'-' if lat is None else f'{lat:.1f}'} frames mean "
                     f"over {m['label_tracks'] - m['label_tracks_never_reported']} label tracks "
                     f"reported ({m['label_tracks_never_reported']} of {m['label_tracks']} never)")
        lines.append(f"id kept after a label gap >= {GAP_MIN_FRAMES} frames: "
                     f"{'-' if kept is None else f'{kept:.0%}'} of {m['gap_episodes_matched']} "
                     f"gaps matched on both sides ({m['gap_episodes']} gaps)")
        return "\n".join(lines)


def _cell(summary: dict[str, Any], col: str) -> str:
    from sim.metrics.units import cell  # start-up: loads sim.metrics.units

    return cell(summary, col, _RATES)


# ----------------------------------------------------------------------------------------
# the evaluation

class KittiEvaluation:
    """Labels and sequences prepared once; ``evaluate`` scores one tracks folder against them.

    labels: folder of KITTI label files NNNN.txt(.gz) (default the vendored training labels);
    split: ``val``, ``train-minus-val``, ``training`` or a list ``0001,0006``; calib: folder of
    calib files (for the BEV distances of the range bins; default the vendored calibration)."""

    def __init__(self, labels: str | Path | None = None, split: str = "val",
                 calib: str | Path | None = None) -> None:
        self.labels_dir = Path(labels) if labels is not None else vendored.LABELS
        self.calib_dir = Path(calib) if calib is not None else vendored.CALIB
        if not self.calib_dir.is_dir():
            raise UserError(f"{self.calib_dir}: calibration folder not found")
        files = label_sequences(self.labels_dir)
        self.sequences = resolve_split(split, list(files), str(self.labels_dir))
        self._tmp = Path(tempfile.mkdtemp(prefix="robmot-eval-"))
        # removed by close(), or when the object is collected, or at interpreter exit
        self._cleanup = weakref.finalize(self, shutil.rmtree, str(self._tmp), True)
        self._gt = self._tmp / "gt"
        (self._gt / "label_02").mkdir(parents=True)
        self.n_frames: dict[str, int] = {}
        self._label_dist: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self._label_ids: dict[str, int] = {}     # distinct Car label ids (MAX_ID_PAIRS)
        for seq in self.sequences:
            labels_seq, boxes = self._lidar(files[seq])
            if labels_seq.layout != "tracking":
                raise UserError(
                    f"{files[seq]}: expected KITTI labels (frame, track id, type, ...)"
                )
            ids = _remap_ids(labels_seq.track_id)
            (self._gt / "label_02" / f"{seq}.txt").write_bytes(
                _trackeval_text(read_text(files[seq]), ids, labels_seq.track_id))
            self.n_frames[seq] = labels_seq.n_frames
            self._label_ids[seq] = _scored_ids(labels_seq)
            self._label_dist[seq] = _distance_table(boxes.frame, ids, boxes.xyz)
        self._runs = 0
        self._gt_raw: dict[str, Any] = {}       # sequence -> TrackEval's raw label data, read once

    # -- lifetime ------------------------------------------------------------------------
    def close(self) -> None:
        if getattr(self, "_cleanup", None) is not None:
            self._cleanup()

    def __enter__(self) -> KittiEvaluation:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # -- scoring -------------------------------------------------------------------------
    def evaluate(self, tracks_dir: str | Path, sequences: Iterable[str] | None = None,
                 by_range: bool = True,
                 missing: str = "empty") -> KittiResult:
        """Score TRACKS_DIR/NNNN.txt(.gz) on the split (or on `sequences`, a subset of it).

        A split sequence without a file is named in a MissingSequenceWarning and in the
        result's `missing`; missing="empty" scores it as empty (all misses, the official
        evaluation's rule), "skip" leaves it out (the scores are those of the sequences
        present). A bad file is a UserError naming file and line. by_range=False skips the
        range bins (a quarter of the time; their scores are None)."""
        if missing not in MISSING_RULES:
            raise ValueError(f"missing: expected one of {', '.join(MISSING_RULES)}, got "
                             f"{missing!r}")
        seqs = tuple(self.sequences if sequences is None else sequences)
        outside = [s for s in seqs if s not in self.sequences]
        if outside:
            raise UserError(f"sequences {', '.join(outside)} are not in the prepared split")
        tracks_dir = Path(tracks_dir)
        present = self._tracker_files(tracks_dir)
        absent = [s for s in seqs if s not in present]
        if missing == "skip":
            seqs = tuple(s for s in seqs if s in present)
            if not seqs:
                raise UserError(f"{tracks_dir}: no tracks file for any sequence to score "
                                f"({', '.join(absent)})")
        self._runs += 1
        key = f"t{self._runs}"
        data_dir = self._tmp / "trackers" / key / "data"
        data_dir.mkdir(parents=True)
        track_dist = {}
        for seq in seqs:
            if seq in present:
                text, dist = self._check_tracks(present[seq], seq)
                track_dist[seq] = dist
            else:
                # (mypy counts the starred list as open-ended: it is two arrays)
                text, track_dist[seq] = b"", _distance_table(*[np.zeros(0, np.int64)] * 2,  # type: ignore[call-arg]
                                                             np.zeros((0, 3)))
            (data_dir / f"{seq}.txt").write_bytes(text)
        if absent:
            warnings.warn(f"{tracks_dir}: no tracks for sequence(s) {', '.join(absent)}: "
                          f"{MISSING_RULES[missing]}", MissingSequenceWarning, stacklevel=2)
        with open(self._gt / f"evaluate_tracking.seqmap.{key}", "w") as fh:
            for seq in seqs:
                fh.write(f"{seq} empty 000000 {self.n_frames[seq]:06d}\n")
        dataset = _dataset_class(self._gt_raw)({
            "GT_FOLDER": str(self._gt), "TRACKERS_FOLDER": str(self._tmp / "trackers"),
            "OUTPUT_FOLDER": str(self._tmp / "out"), "TRACKERS_TO_EVAL": [key],
            "CLASSES_TO_EVAL": [CLASS], "SPLIT_TO_EVAL": key, "PRINT_CONFIG": False})
        metrics = _metric_objects()
        groups = GROUPS if by_range else ("all",)
        per_seq: dict[str, Scores]
        raws: dict[str, dict[str, Any]]
        per_seq, raws, counts = {}, {g: {} for g in groups}, Counts()
        for seq in seqs:
            raw = dataset.get_raw_seq_data(key, seq)
            seq_raw = {}
            for g in groups:
                data = dataset.get_preprocessed_seq_data(
                    raw if g == "all" else _range_bin_raw(raw, RANGE_BINS.index(g),
                                                          self._label_dist[seq], track_dist[seq]),
                    CLASS)
                seq_raw[g] = {m: metrics[m].eval_sequence(data) for m in METRICS}
                raws[g][seq] = seq_raw[g]
                if g == "all":
                    c = _measures(data)
            counts += c
            per_seq[seq] = _scores(seq_raw, c, metrics, single=True)
        combined = {g: {m: metrics[m].combine_sequences({s: raws[g][s][m] for s in seqs})
                        for m in METRICS} for g in groups}
        shutil.rmtree(data_dir.parent, ignore_errors=True)
        return KittiResult(str(tracks_dir), str(self.labels_dir), per_seq,
                           _scores(combined, counts, metrics, single=False), tuple(absent),
                           missing)

    # -- input checks --------------------------------------------------------------------
    def _tracker_files(self, tracks_dir: Path) -> dict[str, Path]:
        if not tracks_dir.is_dir():
            raise UserError(f"{tracks_dir}: tracks folder not found")
        files = {sequence_name(p): p for p in sequence_files(tracks_dir, "tracks")}
        unknown = sorted(set(files) - set(self.n_frames) - set(label_sequences(self.labels_dir)))
        if unknown:
            raise UserError(f"{files[unknown[0]]}: sequence {unknown[0]} has no labels in "
                            f"{self.labels_dir}")
        return files

    def _lidar(self, path: Path, check_sizes: bool = True) -> tuple[KittiSequence, LidarBoxes]:
        seq = read_sequence(path, check_sizes)
        calib = read_calib(companion(self.calib_dir, path, "calibration")) if len(seq) else None
        return seq, to_lidar(seq, calib)

    def _check_tracks(self, path: Path,
                      seq_name: str) -> tuple[bytes, tuple[np.ndarray, np.ndarray]]:
        """The file's text for TrackEval (ids remapped, _trackeval_text), after the checks
        TrackEval would fail on with a traceback (layout, frames past the sequence's end,
        negative or repeated ids)."""
        seq, boxes = self._lidar(path, check_sizes=False)    # scored by their 2D boxes
        if len(seq) and seq.layout != "tracking":
            raise InputFormatError(path, _line_of_row(path, 0), "expected KITTI tracking "
                                   "results (frame, track id, type, ..., 17 or 18 columns), got "
                                   "the detection layout without a track id")
        n = self.n_frames[seq_name]
        bad = np.flatnonzero(seq.frame >= n)
        if bad.size:
            raise InputFormatError(path, _line_of_row(path, int(bad[0])),
                                   f"frame {int(seq.frame[bad[0]])} is past the end of sequence "
                                   f"{seq_name} ({n} frames, 0-{n - 1})")
        bad = np.flatnonzero((seq.track_id < 0) & (seq.type != "DontCare"))
        if bad.size:
            raise InputFormatError(path, _line_of_row(path, int(bad[0])),
                                   f"track id {int(seq.track_id[bad[0]])}: expected an id >= 0 "
                                   "(detections, not tracks?)")
        # TrackEval scores the Car rows with ids >= 0 and needs their ids unique per frame
        scored = np.flatnonzero((seq.track_id >= 0) & (np.char.lower(seq.type) == CLASS))
        ids = _remap_ids(seq.track_id)          # a key per (frame, id): ids < 2**32 here
        keys = seq.frame[scored] * _KEY_STRIDE + ids[scored]
        order = np.argsort(keys, kind="stable")
        dup = np.flatnonzero(np.diff(keys[order]) == 0)
        if dup.size:
            row = int(scored[order[dup[0] + 1]])
            raise InputFormatError(path, _line_of_row(path, row),
                                   f"track id {int(seq.track_id[row])} appears twice in frame "
                                   f"{int(seq.frame[row])}")
        n_label, n_track = self._label_ids[seq_name], _scored_ids(seq)
        if n_label * n_track > MAX_ID_PAIRS:
            raise UserError(f"{path}: {n_track:,} distinct Car track ids against {n_label:,} "
                            f"label ids in sequence {seq_name} are {n_label * n_track:,} id "
                            f"pairs, more than the {MAX_ID_PAIRS:,} scored per sequence "
                            f"(TrackEval's HOTA would hold "
                            f"{n_label * n_track * _HOTA_BYTES_PER_PAIR / 1e9:.1f} GB of dense "
                            "matrices; fewer, longer tracks, or split the sequence)")
        return (_trackeval_text(read_text(path), ids, seq.track_id),
                _distance_table(boxes.frame, ids, boxes.xyz))


def evaluate_folder(tracks_dir: str | Path, labels: str | Path | None = None, split: str = "val",
                    calib: str | Path | None = None, sequences: Iterable[str] | None = None,
                    by_range: bool = True, missing: str = "empty") -> KittiResult:
    """One-shot ``KittiEvaluation(labels, split, calib).evaluate(tracks_dir, ...)``."""
    with KittiEvaluation(labels, split, calib) as ev:
        return ev.evaluate(tracks_dir, sequences, by_range, missing)


# ----------------------------------------------------------------------------------------
# helpers

def _scored_ids(seq: KittiSequence) -> int:
    """Distinct ids >= 0 of a sequence's Car rows (those TrackEval's metrics keep)."""
    car = (seq.track_id >= 0) & (np.char.lower(seq.type) == CLASS)
    return int(np.unique(seq.track_id[car]).size)


# ids below this reach TrackEval as written (its per-sequence id map of max(id) + 1 floats
# then takes at most 8 MB); a file with a larger id has its ids remapped (_remap_ids)
PLAIN_ID_BOUND = 1_000_000


def _remap_ids(track_id: np.ndarray) -> np.ndarray:
    """The ids robmot eval hands TrackEval for a file's `track_id` (read_sequence's, one per
    non-blank line): `track_id` itself when every id is below PLAIN_ID_BOUND, else the ids
    >= 0 as 0..n-1 (n distinct ids, in increasing order of the file's ids; negative ids -1).

    TrackEval reads ids as float64 (2**63 - 1 overflows to a negative size; ids past 2**53
    merge) and allocates max(id) + 1 entries per sequence (an id of 1e11 asks for 745 GiB):
    remapped, its id tables hold n <= rows entries. The scores do not depend on the id
    values, only on which rows share one."""
    if not track_id.size or track_id.max() < PLAIN_ID_BOUND:
        return track_id
    ids = np.full(track_id.shape, -1, np.int64)
    known = track_id >= 0
    ids[known] = np.unique(track_id[known], return_inverse=True)[1].reshape(-1)
    return ids


def _trackeval_text(data: bytes, ids: np.ndarray, track_id: np.ndarray) -> bytes:
    """The text TrackEval reads for a KITTI tracking file's text `data` (read_text: UTF-8, no
    byte order mark) whose rows' ids are `track_id`: `data` itself when `ids` is `track_id`
    (not remapped), else column 2 replaced by `ids` (one per non-blank line, in order) and
    the columns rejoined by single spaces (TrackEval's csv reader takes one delimiter)."""
    if ids is track_id:
        return data
    out, k = [], 0
    for line in data.splitlines():
        tokens = line.split()
        if not tokens:
            continue
        tokens[1] = b"%d" % ids[k]
        out.append(b" ".join(tokens))
        k += 1
    if k != len(ids):            # read_sequence gives one row per non-blank line
        raise AssertionError(f"{k} lines, {len(ids)} rows")
    return b"\n".join(out) + (b"\n" if out else b"")


def _dataset_class(gt_cache: dict[str, Any]) -> Any:
    """TrackEval's Kitti2DBox, reading each label file once per KittiEvaluation (its raw
    label data does not depend on the tracker; TrackEval reads it again for every tracker)."""
    from trackeval.datasets import Kitti2DBox  # optional: trackeval (the testbed extra)

    class CachedLabels(Kitti2DBox):  # type: ignore[misc]  # trackeval: no annotations
        def _load_raw_file(self, tracker: Any, seq: str, is_gt: bool) -> Any:
            if not is_gt:
                return super()._load_raw_file(tracker, seq, is_gt)
            if seq not in gt_cache:
                gt_cache[seq] = super()._load_raw_file(tracker, seq, is_gt)
            return dict(gt_cache[seq])

    return CachedLabels


def _metric_objects() -> dict[str, Any]:
    from trackeval.metrics import CLEAR, HOTA  # optional: trackeval (the testbed extra)


    cfg = {"THRESHOLD": 0.5, "PRINT_CONFIG": False}
    return {"HOTA": HOTA(), "CLEAR": CLEAR(dict(cfg)), "Identity": identity_metric(dict(cfg))}


def _summary(raw: dict[str, Any]) -> dict[str, Any]:
    out = summary(raw)
    out["AssRe"] = float(np.mean(raw["HOTA"]["AssRe"]))
    out["AssPr"] = float(np.mean(raw["HOTA"]["AssPr"]))
    return out


def _scores(raw_by_group: dict[str, Any], counts: Counts, metrics: dict[str, Any],
            single: bool) -> Scores:
    """Scores from raw results per group; a single sequence's scores go through
    combine_sequences too, as TrackEval's own COMBINED_SEQ row does for the combined ones."""
    if single:
        raw_by_group = {g: {m: metrics[m].combine_sequences({"s": r[m]}) for m in METRICS}
                        for g, r in raw_by_group.items()}
    by_range = {}
    for g in RANGE_BINS:
        s = _summary(raw_by_group[g]) if g in raw_by_group else {}
        by_range[g] = {k: s.get(k) for k in BIN_KEYS}
    return Scores(_summary(raw_by_group["all"]), by_range, counts.summary())


def _distance_table(frame: np.ndarray, track_id: np.ndarray,
                    xyz: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(sorted (frame, id) keys, BEV distance to the LiDAR [m]) for lookups by box."""
    keys = np.asarray(frame, np.int64) * _KEY_STRIDE + np.asarray(track_id, np.int64)
    dist = np.hypot(xyz[:, 0], xyz[:, 1]) if len(keys) else np.zeros(0)
    order = np.argsort(keys, kind="stable")
    return keys[order], dist[order]


def _lookup(table: tuple[np.ndarray, np.ndarray], t: int, ids: np.ndarray) -> np.ndarray:
    keys, dist = table
    q = t * _KEY_STRIDE + np.asarray(ids, np.int64)
    if not len(keys):
        return np.full(q.shape, np.inf)
    i = np.minimum(np.searchsorted(keys, q), len(keys) - 1)
    return np.where(keys[i] == q, dist[i], np.inf)


def _bin_of(dist: np.ndarray) -> np.ndarray:
    return np.searchsorted(np.asarray(RANGE_EDGES_M), dist, side="right")


def _range_bin_raw(raw: dict[str, Any], b: int, label_dist: tuple[np.ndarray, np.ndarray],
                   track_dist: tuple[np.ndarray, np.ndarray]) -> dict[str, Any]:
    """TrackEval raw data restricted to range bin b (see the module docstring)."""
    out = dict(raw)
    gt_classes, keep_cols = [], []
    for t in range(raw["num_timesteps"]):
        cls = raw["gt_classes"][t]
        in_b = _bin_of(_lookup(label_dist, t, raw["gt_ids"][t])) == b
        gt_classes.append(np.where((cls == _CAR) & ~in_b, _VAN, cls))
        sim = raw["similarity_scores"][t]
        car_b = (cls == _CAR) & in_b
        overlaps = (sim[car_b] >= 0.5 - np.finfo(float).eps).any(axis=0) if car_b.any() else \
            np.zeros(sim.shape[1], bool)
        keep_cols.append((_bin_of(_lookup(track_dist, t, raw["tracker_ids"][t])) == b) | overlaps)
    out["gt_classes"] = gt_classes
    for k in ("tracker_ids", "tracker_classes", "tracker_confidences"):
        out[k] = [a[m] for a, m in zip(raw[k], keep_cols, strict=False)]
    out["tracker_dets"] = [
        np.asarray(a)[m] for a, m in zip(raw["tracker_dets"], keep_cols, strict=False)
    ]
    out["similarity_scores"] = [
        s[:, m] for s, m in zip(raw["similarity_scores"], keep_cols, strict=False)
    ]
    return out


def _measures(data: dict[str, Any]) -> Counts:
    """Confirmation latency and id kept after label gaps, from TrackEval's preprocessed data."""
    first_seen: dict[int, int] = {}
    first_hit: dict[int, int] = {}
    frames_of: dict[int, list[Any]] = {}
    hit_of: dict[int, dict[Any, Any]] = {}
    for t in range(data["num_timesteps"]):
        g_ids, k_ids = data["gt_ids"][t], data["tracker_ids"][t]
        for g in g_ids:
            g = int(g)
            first_seen.setdefault(g, t)
            frames_of.setdefault(g, []).append(t)
        rows, cols = _match(data["similarity_scores"][t])
        for r, c in zip(rows, cols, strict=False):
            g = int(g_ids[r])
            first_hit.setdefault(g, t)
            hit_of.setdefault(g, {})[t] = int(k_ids[c])
    c = Counts(label_tracks=len(first_seen), reported_tracks=len(first_hit))
    c.latencies = [first_hit[g] - first_seen[g] for g in sorted(first_hit)]
    c.latency_sum = int(sum(c.latencies))
    for g, frames in frames_of.items():
        fr = np.asarray(frames)
        hits = hit_of.get(g, {})
        for i in np.flatnonzero(np.diff(fr) - 1 >= GAP_MIN_FRAMES):
            c.gap_episodes += 1
            before = [t for t in fr[:i + 1] if t in hits]
            after = [t for t in fr[i + 1:] if t in hits]
            if before and after:
                c.gap_matched += 1
                c.gap_kept += int(hits[before[-1]] == hits[after[0]])
    return c


def _line_of_row(path: str | Path, row: int) -> int:
    """1-based line number of the row-th non-blank line of a KITTI file."""
    k = -1
    for lineno, line in enumerate(read_bytes(path).splitlines(), 1):
        if line.strip():
            k += 1
            if k == row:
                return lineno
    return lineno if k >= 0 else 1
