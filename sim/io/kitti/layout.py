"""What a KITTI tracking / detection file looks like: its name, compression, columns and the
bounds every reader and writer here keeps (sim.io.kitti)."""
from __future__ import annotations

import re
import zlib
from pathlib import Path

from sim.base.errors import InputFormatError, UserError

_BOX_COLS = ["truncated", "occluded", "alpha", "x1", "y1", "x2", "y2", "h", "w", "l",
             "x", "y", "z", "rotation_y"]
_FLOAT_COLS = _BOX_COLS + ["score"]
_INT_RE = re.compile(r"^[+-]?\d+$")

# The run folder's tracks layout (sim.run.folder): KITTI tracking's 18 columns, then these,
# 1-based columns 19-32; a number or `nan` each (a whole column of `nan`: the tracker did not
# provide that field). Only files with exactly 18 + len(STATE_COLS) columns are read so.
STATE_COLS = ("reported", "confirmed", "matched", "det_index", "pred_x", "pred_y", "pred_z",
              "world_x", "world_y", "world_z", "world_l", "world_w", "world_h", "world_yaw")
N_STATE_LAYOUT = 18 + len(STATE_COLS)

# Bounds every file read or written here keeps (what the writer writes, the reader reads):
# frame numbers (a day at 10 Hz is 864,000 frames; the pose table is built per frame),
# |value| of a box number, and of a score (a track's validity score f_t sums its detections'
# scores over its frames, so it may grow past a detection's bound).
MAX_FRAME = 999_999
MAX_ABS = 1e7          # [m] positions and sizes, [px] 2D boxes, [rad] angles
MAX_ABS_SCORE = 1e15


def _limit(col: str) -> float:
    return MAX_ABS_SCORE if col == "score" else MAX_ABS


def _layout_columns(tracking: bool, has_score: bool, state: bool = False) -> list[str]:
    head = ["frame", "track_id", "type"] if tracking else ["frame", "type"]
    return head + _BOX_COLS + (["score"] if has_score else []) + (list(STATE_COLS) if state
                                                                  else [])


def _layout_of(tokens: list[str], path: str | Path, line: int) -> tuple[bool, bool, bool]:
    """(tracking layout?, has score?, run-folder state columns?) from the first box line's
    tokens."""
    n = len(tokens)
    tracking = n >= 2 and bool(_INT_RE.match(tokens[1]))
    if tracking and n in (17, 18, N_STATE_LAYOUT):
        return True, n >= 18, n == N_STATE_LAYOUT
    if not tracking and n in (16, 17):
        return False, n == 17, False
    want = (f"17 or 18 (tracking layout) columns, or {N_STATE_LAYOUT} (a run folder's tracks)"
            if tracking else "16 or 17 (detection layout) columns")
    raise InputFormatError(path, line, f"expected {want}, got {n}")



# ----------------------------------------------------------------------------------------
# files

_SEQ_FILE_RE = re.compile(r"(\d{4,})\.txt(?:\.gz)?")


# The most a file read here may hold decompressed: the largest vendored file is 4 MB (CasA
# 0009, 1.6 MB gzipped); 64 times that leaves room for long recordings, and a gzip bomb (a
# 1.7 MB gzip of 400 MB of zeros) is refused before its bytes are held.
MAX_FILE_BYTES = 256 * 1024 * 1024


KEEP_DECOMPRESSED = 64 << 20   # decompressed pieces are kept up to this; past it, only measured


def _gunzip(data: bytes, path: Path, what: str) -> bytes:
    """gzip data decompressed, refused (UserError) when it would hold more than MAX_FILE_BYTES
    -- decompressed in 16 MiB pieces, kept while they stay under KEEP_DECOMPRESSED (one pass
    for every ordinary file) and past that only measured and decompressed again once they are
    known to fit, so a gzip bomb costs no more memory than that -- or when the bytes are not
    gzip at all (an empty file included: gzip.decompress reads it as no data)."""
    import gzip  # start-up: loads gzip

    if not data:
        raise UserError(f"{path}: cannot read{what}: not a gzip file (empty; a .gz name needs "
                        f"gzip data)")
    kept: list[bytes] | None
    size, rest, kept = 0, data, []
    while rest:
        d = zlib.decompressobj(16 + zlib.MAX_WBITS)      # one gzip member
        piece = d.decompress(rest, 1 << 24)
        while True:
            size += len(piece)
            if kept is not None:
                kept.append(piece)
                if size > KEEP_DECOMPRESSED:
                    kept = None                           # too large to keep: measure only
            if not d.unconsumed_tail or size > MAX_FILE_BYTES:
                break
            piece = d.decompress(d.unconsumed_tail, 1 << 24)
        if size > MAX_FILE_BYTES:
            raise UserError(f"{path}: cannot read{what}: more than {MAX_FILE_BYTES >> 20} MiB "
                            f"decompressed (the bound of a file read here)")
        if not d.eof:
            raise EOFError("compressed data ended before the end-of-stream marker")
        if kept is not None:
            kept.append(d.flush())
        rest = d.unused_data.lstrip(b"\0")               # gzip allows trailing zero padding
    return b"".join(kept) if kept is not None else gzip.decompress(data)


def read_bytes(path: str | Path, what: str = "") -> bytes:
    """A file's bytes, gunzipped when its name ends in ``.gz``; one UserError when it cannot
    be read, is not valid gzip or holds more than MAX_FILE_BYTES."""
    path = Path(path)
    what = f" {what}" if what else ""
    try:
        if path.stat().st_size > MAX_FILE_BYTES:
            raise UserError(f"{path}: cannot read{what}: more than {MAX_FILE_BYTES >> 20} MiB "
                            f"(the bound of a file read here)")
        data = path.read_bytes()
        return _gunzip(data, path, what) if path.name.endswith(".gz") else data
    except OSError as exc:
        raise UserError(f"{path}: cannot read{what}: {exc.strerror or exc}") from None
    except (EOFError, zlib.error) as exc:
        raise UserError(f"{path}: cannot read{what}: truncated or corrupt gzip ({exc})") from None


_BOM = b"\xef\xbb\xbf"


def read_text(path: str | Path, what: str = "") -> bytes:
    """A KITTI text file's bytes (read_bytes), checked to be UTF-8 text: a leading UTF-8 byte
    order mark (as some Windows editors write) is dropped; a byte that is not UTF-8 (a Latin-1
    "\xe4" in a type name) is one InputFormatError naming the file, the line and the byte,
    never a UnicodeDecodeError from a reader further on. Every reader of KITTI sequence files
    (read_sequence, and the label and track text robmot eval hands TrackEval) goes through it."""
    data = read_bytes(path, what)
    if data.startswith(_BOM):
        data = data[len(_BOM):]
    if not data.isascii():       # the usual case costs one pass
        try:
            data.decode("utf-8")
        except UnicodeDecodeError as exc:
            line = data.count(b"\n", 0, exc.start) + 1
            col = exc.start - (data.rfind(b"\n", 0, exc.start) + 1) + 1
            raise InputFormatError(path, line, f"byte 0x{data[exc.start]:02x} (character "
                                   f"{col} of the line) is not UTF-8 text (KITTI files are "
                                   "ASCII)") from None
    return data


def sequence_name(path: str | Path) -> str:
    """'0001' for 0001.txt or 0001.txt.gz."""
    m = _SEQ_FILE_RE.fullmatch(Path(path).name)
    return m.group(1) if m else Path(path).stem

