"""KITTI tracking training splits by name, and the sequences of a labels folder.

``val`` is the split CasTrack and AB3DMOT use and the RobMOT paper calls "validation";
``train-minus-val`` is the other ten sequences; ``training`` all 21. A comma-separated list of
sequence names (``0001,0006`` or ``1,6``) is a split too.
"""
from __future__ import annotations

from collections.abc import Iterable
from pathlib import Path

from sim.base.errors import UserError

VAL = ("0001", "0006", "0008", "0010", "0012", "0013", "0014", "0015", "0016", "0018", "0019")
TRAINING = tuple(f"{i:04d}" for i in range(21))
TRAIN_MINUS_VAL = tuple(s for s in TRAINING if s not in VAL)
SPLITS: dict[str, tuple[str, ...]] = {
    "val": VAL,
    "train-minus-val": TRAIN_MINUS_VAL,
    "training": TRAINING,
}


def resolve_split(
    text: str, available: list[str] | tuple[str, ...], where: str
) -> tuple[str, ...]:
    """The sequences a split names, checked against `available` (the labels folder's).

    `where` names the labels folder in errors."""
    text = str(text).strip()
    if text in SPLITS:
        seqs = SPLITS[text]
    else:
        parts = [p.strip() for p in text.split(",") if p.strip()]
        if not parts or not all(p.isdigit() for p in parts):
            raise UserError(f"--split {text!r}: expected {', '.join(SPLITS)} or a comma-separated "
                            "list of sequence numbers, e.g. 0001,0006")
        seqs = tuple(dict.fromkeys(f"{int(p):04d}" for p in parts))
    unknown = [s for s in seqs if s not in available]
    if unknown:
        raise UserError(f"--split {text}: sequence(s) {', '.join(unknown)} have no labels in "
                        f"{where} (it has {_ranges(available)})")
    return seqs


def _ranges(names: Iterable[str]) -> str:
    names = sorted(names)
    if not names:
        return "none"
    return f"{len(names)} sequences, {names[0]}–{names[-1]}"


def label_sequences(labels_dir: Path) -> dict[str, Path]:
    """{sequence name: label file} of a labels folder (NNNN.txt or NNNN.txt.gz)."""
    # imported here, not at the top: start-up (loads numpy)
    from sim.io.kitti import sequence_files, sequence_name

    return {sequence_name(p): p for p in sequence_files(labels_dir, "labels")}
