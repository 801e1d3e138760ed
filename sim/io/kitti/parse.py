"""Parsing one KITTI sequence file (either layout, .txt or .txt.gz) into a KittiSequence, in
camera coordinates (sim.io.kitti)."""
from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from sim.base.errors import InputFormatError
from sim.io.kitti.layout import (
    _FLOAT_COLS,
    _INT_RE,
    MAX_FRAME,
    STATE_COLS,
    _layout_columns,
    _layout_of,
    _limit,
    read_text,
)


@dataclass(frozen=True, eq=False)
class KittiSequence:
    """All K boxes of one ``NNNN.txt``, struct of arrays, KITTI camera coordinates.

    frame (K,) int64; track_id (K,) int64 (-1 in the detection layout); type (K,) str;
    truncated, occluded, alpha (K,); bbox2d (K,4) x1 y1 x2 y2 [px]; hwl (K,3) [m];
    xyz_cam (K,3) bottom centre [m]; rotation_y (K,) [rad]; score (K,) (nan when absent).
    layout: "tracking" | "detection"; has_score: whether the file had a score column.
    state: a run folder's tracks file (sim.run.folder): {column: (K,) float64} of its
    columns after the 18 (layout.STATE_COLS; `nan` where the file has nan); else None.
    """

    path: str
    frame: np.ndarray
    track_id: np.ndarray
    type: np.ndarray
    truncated: np.ndarray
    occluded: np.ndarray
    alpha: np.ndarray
    bbox2d: np.ndarray
    hwl: np.ndarray
    xyz_cam: np.ndarray
    rotation_y: np.ndarray
    score: np.ndarray
    layout: str = "detection"
    has_score: bool = True
    state: dict[str, np.ndarray] | None = None

    def __len__(self) -> int:
        n: int = self.frame.shape[0]
        return n

    @property
    def n_frames(self) -> int:
        """Frames 0..max(frame): a frame without boxes is still a frame."""
        return int(self.frame.max()) + 1 if len(self) else 0

    @staticmethod
    def empty(path: str | Path) -> KittiSequence:
        z = np.zeros(0)
        return KittiSequence(str(path), np.zeros(0, np.int64), np.zeros(0, np.int64),
                             np.zeros(0, "<U8"), z, z, z, np.zeros((0, 4)), np.zeros((0, 3)),
                             np.zeros((0, 3)), z, z)


def read_sequence(path: str | Path, check_sizes: bool = True) -> KittiSequence:
    """Parse one KITTI sequence file (either layout, .txt or .txt.gz). Empty file: empty
    sequence.

    check_sizes: reject a negative h, w or l outside ``DontCare`` rows (labels and detections).
    Tracker results need not carry a 3D size (2D trackers write -1, the authors' C++ writes its
    world x, y and -1 there): read them with ``check_sizes=False``."""
    path = Path(path)
    data = read_text(path)
    first = _first_box_line(data)
    if first is None:
        return KittiSequence.empty(path)
    lineno, tokens = first
    tracking, has_score, state = _layout_of(tokens, path, lineno)
    cols = _layout_columns(tracking, has_score, state)
    arrays = _parse_fast(data, cols)
    if arrays is None or _first_invalid_row(arrays, check_sizes) is not None:
        arrays = _parse_slow(data, cols, path, check_sizes)  # names the first bad line, or accepts
    return _to_sequence(path, arrays, tracking, has_score, state)


def _first_box_line(data: bytes) -> tuple[int, list[str]] | None:
    """(line number, tokens) of the first non-blank line, without splitting the whole file."""
    start, lineno = 0, 1
    while start < len(data):
        end = data.find(b"\n", start)
        end = len(data) if end < 0 else end
        tokens = data[start:end].split()
        if tokens:
            return lineno, [t.decode("utf-8", "replace") for t in tokens]
        start, lineno = end + 1, lineno + 1
    return None


def _parse_fast(data: bytes, cols: list[str]) -> dict[str, np.ndarray] | None:
    """Whole file through pyarrow.csv; None when pyarrow rejects it."""
    # optional: pyarrow (the testbed extra)
    import pyarrow as pa
    import pyarrow.csv as pcsv

    types = {c: pa.float64() for c in cols}
    types["frame"] = pa.int64()
    types["type"] = pa.dictionary(pa.int32(), pa.string())
    if "track_id" in cols:
        types["track_id"] = pa.int64()
    # use_threads=False: a process that exits soon after a threaded read aborts now and
    # then (SIGABRT, 'terminate called without an active exception', exit 134 instead of
    # the error's 2; 5 of 60 tries at load 5, cf. apache/arrow#34314); single-threaded,
    # parsing all 57 MB of the vendored detections takes 0.30 s instead of 0.23 s
    try:
        table = pcsv.read_csv(
            pa.BufferReader(data),
            read_options=pcsv.ReadOptions(column_names=cols, use_threads=False),
            parse_options=pcsv.ParseOptions(delimiter=" ", quote_char=False, double_quote=False,
                                            escape_char=False, newlines_in_values=False,
                                            ignore_empty_lines=True),
            convert_options=pcsv.ConvertOptions(column_types=types, null_values=[],
                                                 strings_can_be_null=False,
                                                 quoted_strings_can_be_null=False,
                                                 check_utf8=False))
    except (pa.ArrowInvalid, pa.ArrowTypeError, pa.ArrowNotImplementedError):
        return None
    out = {
        c: _column_numpy(table.column(c), np.int64 if c in ("frame", "track_id") else np.float64)
        for c in cols
        if c != "type"
    }
    out["type"] = _dictionary_strings(table.column("type"))
    return out


# pyarrow's to_numpy / pa.array / Python scalars import pandas (~0.5 s): read and build
# arrays through their buffers instead


def _column_numpy(col: Any, dtype: Any) -> np.ndarray:
    """A null-free numeric ChunkedArray as one numpy array, chunk buffers viewed in place."""
    parts = [_column_numpy_array(ch, dtype) for ch in col.chunks]
    out: np.ndarray = np.concatenate(parts) if parts else np.zeros(0, dtype)
    return out


def _dictionary_strings(col: Any) -> np.ndarray:
    col = col.unify_dictionaries()
    if not col.num_chunks or not len(col.chunk(0).dictionary):
        return np.zeros(0, "<U8")
    names = np.asarray(col.chunk(0).dictionary.to_pylist(), dtype=str)
    codes = np.concatenate([_column_numpy_array(ch.indices, np.int32) for ch in col.chunks])
    out: np.ndarray = names[codes]
    return out


def _column_numpy_array(arr: Any, dtype: Any) -> np.ndarray:
    dtype = np.dtype(dtype)
    out: np.ndarray = np.frombuffer(arr.buffers()[1], dtype=dtype, count=len(arr),
                                    offset=arr.offset * dtype.itemsize)
    return out


def _first_invalid_row(a: dict[str, np.ndarray], check_sizes: bool = True) -> int | None:
    """Row index of the first value the format forbids, else None (vectorised check)."""
    bad = (a["frame"] < 0) | (a["frame"] > MAX_FRAME)
    for c in _FLOAT_COLS:
        if c in a:
            bad |= ~(np.abs(a[c]) <= _limit(c))      # nan/inf too
    for c in STATE_COLS:
        if c in a:
            bad |= ~(np.isnan(a[c]) | (np.abs(a[c]) <= _limit(c)))   # nan: not provided
    if check_sizes:
        care = a["type"] != "DontCare"       # KITTI writes DontCare boxes with size -1
        bad |= care & ((a["h"] < 0) | (a["w"] < 0) | (a["l"] < 0))
    idx = np.flatnonzero(bad)
    return int(idx[0]) if idx.size else None


def _parse_slow(data: bytes, cols: list[str], path: str | Path,
                check_sizes: bool = True) -> dict[str, np.ndarray]:
    """Line by line: raise InputFormatError at the first bad line, else return the arrays."""
    ncol = len(cols)
    rows, types = [], []
    for lineno, raw in enumerate(data.splitlines(), 1):
        tokens = raw.decode("utf-8", "replace").split()
        if not tokens:
            continue
        if len(tokens) != ncol:
            raise InputFormatError(path, lineno, f"expected {ncol} columns like the first box "
                                   f"line, got {len(tokens)}")
        rows.append(_check_line(tokens, cols, path, lineno, check_sizes))
        types.append(tokens[cols.index("type")])
    num = [c for c in cols if c != "type"]
    mat = np.array(rows, dtype=np.float64).reshape(len(rows), len(num))
    out = {c: mat[:, i] for i, c in enumerate(num)}
    out["frame"] = out["frame"].astype(np.int64)
    if "track_id" in out:
        out["track_id"] = out["track_id"].astype(np.int64)
    out["type"] = np.asarray(types, dtype=str)
    return out


def _check_line(tokens: list[str], cols: list[str], path: str | Path, lineno: int,
                check_sizes: bool = True) -> list[float]:
    vals: list[float] = []
    v: float
    for name, tok in zip(cols, tokens, strict=False):
        if name == "type":
            continue
        if name in ("frame", "track_id"):
            if not _INT_RE.match(tok):
                raise InputFormatError(
                    path, lineno, f"column '{name}': expected an integer, got {tok!r}"
                )
            v = int(tok)
            if name == "frame" and not 0 <= v <= MAX_FRAME:
                raise InputFormatError(path, lineno, f"column 'frame': expected 0 to "
                                       f"{MAX_FRAME:,}, got {tok}")
            if name == "track_id" and abs(v) >= 2**63:
                raise InputFormatError(path, lineno, f"column 'track_id': expected a 64-bit "
                                       f"integer, got {tok}")
        else:
            try:
                v = float(tok)
            except ValueError:
                raise InputFormatError(path, lineno, f"column '{name}': expected a number, "
                                       f"got {tok!r}") from None
            if not math.isfinite(v) and not (name in STATE_COLS and math.isnan(v)):
                raise InputFormatError(path, lineno, f"column '{name}': expected a finite "
                                       f"number, got {tok!r}")
            if abs(v) > _limit(name):
                raise InputFormatError(path, lineno, f"column '{name}': expected |value| <= "
                                       f"{_limit(name):g}, got {tok}")
            if (check_sizes and name in ("h", "w", "l") and v < 0
                    and tokens[cols.index("type")] != "DontCare"):
                raise InputFormatError(
                    path, lineno, f"column '{name}': expected a size >= 0, got {v}"
                )
        vals.append(v)
    return vals


def _to_sequence(path: str | Path, a: dict[str, np.ndarray], tracking: bool, has_score: bool,
                 state: bool = False) -> KittiSequence:
    k = a["frame"].shape[0]
    score = a["score"] if has_score else np.full(k, np.nan)
    return KittiSequence(
        path=str(path),
        frame=np.ascontiguousarray(a["frame"], dtype=np.int64),
        track_id=(np.ascontiguousarray(a["track_id"], dtype=np.int64) if tracking
                  else np.full(k, -1, np.int64)),
        type=a["type"],
        truncated=a["truncated"], occluded=a["occluded"], alpha=a["alpha"],
        bbox2d=np.column_stack([a["x1"], a["y1"], a["x2"], a["y2"]]).reshape(k, 4),
        hwl=np.column_stack([a["h"], a["w"], a["l"]]).reshape(k, 3),
        xyz_cam=np.column_stack([a["x"], a["y"], a["z"]]).reshape(k, 3),
        rotation_y=a["rotation_y"], score=score,
        layout="tracking" if tracking else "detection", has_score=has_score,
        state={c: np.ascontiguousarray(a[c], dtype=np.float64) for c in STATE_COLS}
        if state else None)

