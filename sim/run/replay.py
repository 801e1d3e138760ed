"""Run folders of KITTI replays (`source: {name: kitti}`): files a real detector's would be.

A replay's run folder is a normal run folder (sim/run/runner.py) with three differences, so that
`robmot track` and `robmot eval` treat it exactly as they treat a real detector's files:

- files are named by the KITTI sequence (`truth/0001.txt`, `detections/0001.txt`,
  `detections_meta/0001.txt`, `tracks/0001.txt`), not 0000;
- boxes are written in the sequence's real camera coordinates (its calibration, not the
  identity camera), each with its 2D box: the 3D box's 8 corners through P2, min / max, clipped
  to the image (corners nearer than 0.1 m to the camera plane are moved onto that plane), as
  the 3D detectors' own 2D boxes are made;
- `truth/NNNN.txt` is the sequence's label file itself, DontCare regions and all (plus, with
  a head start the labels cover, a DontCare row over each of its boxes: sim/truth/kitti.py), and
  `metrics.json` gains `kitti`: the official KITTI evaluation (`robmot eval`, Car, 2D IoU) of
  the run's tracks on that sequence, beside the testbed's own BEV metrics (which, as the
  truth file, score the label boxes only: a head start's boxes are DontCare there).

    robmot run kitti_replay --seed 0 --out runs/r1
    robmot track runs/r1/detections out/r1 --preset casa --calib data/kitti/calib
    robmot eval out/r1 --split 0001
"""
from __future__ import annotations

import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np

from sim.io.camera import kitti_image_boxes
from sim.io.files import write_atomic
from sim.io.kitti import read_text


@dataclass(frozen=True, eq=False)
class Replay:
    """Where a replay's files go and how its boxes are written."""

    sequence: str
    labels_file: Path
    calib_dir: Path
    calib: object                 # sim.io.kitti.Calib with P2
    image_size: tuple[int, int]   # (width, height) [px]
    dontcare: tuple = ()          # (frame, x1, y1, x2, y2) rows the truth file adds
    labelled: frozenset = frozenset()   # (frame, track id) of the label file's vehicle rows

    def boxes2d(self, xyz, lwh, yaw) -> np.ndarray:
        """(K,4) x1 y1 x2 y2 [px] of LiDAR-frame boxes (centres), clipped to the image."""
        return kitti_image_boxes(xyz, lwh, yaw, self.calib, self.image_size)

    def labels_only(self, tf, sf):
        """The sensor frame with the truth boxes that are no label rows of frame tf.frame (a
        head start's: sim/truth/kitti.py) made not evaluable, as DontCare: the testbed's own
        metrics then score the labels only, as the truth file and robmot eval do."""
        keep = np.array([(int(tf.frame), int(i)) in self.labelled for i in tf.ids], bool)
        if keep.all() or not len(keep):
            return sf
        return replace(sf, evaluable=sf.evaluable & keep)

    def truth_text(self) -> str:
        """The truth file: the label file, with the `dontcare` rows merged in by frame."""
        text = read_text(self.labels_file).decode()
        if not self.dontcare:
            return text
        lines = [ln for ln in text.splitlines() if ln.strip()]
        rows = [(int(ln.split(maxsplit=1)[0]), ln) for ln in lines]
        rows += [(int(f), f"{int(f)} -1 DontCare -1 -1 -10 {x1:.2f} {y1:.2f} {x2:.2f} {y2:.2f} "
                          "-1 -1 -1 -1000 -1000 -1000 -10")
                 for f, x1, y1, x2, y2 in self.dontcare]
        rows.sort(key=lambda r: r[0])            # stable: the labels' own order within a frame
        return "\n".join(ln for _, ln in rows) + "\n"

    def write_truth(self, path: Path) -> None:
        if not self.dontcare:
            write_atomic(path, read_text(self.labels_file))
            return
        write_atomic(path, self.truth_text().encode())

    def evaluate(self, tracks_dir: Path) -> dict:
        """robmot eval of a folder holding NNNN.txt for this sequence (combined scores)."""
        # imported here, not at the top: start-up (loads numba, scipy)
        from sim.kitti.evaluate import KittiEvaluation

        with tempfile.TemporaryDirectory(prefix="robmot-replay-") as tmp:
            labels = self.labels_file.parent
            if self.dontcare:                   # scored against the truth file as written
                labels = Path(tmp)
                self.write_truth(labels / f"{self.sequence}.txt")
            with KittiEvaluation(labels, self.sequence, self.calib_dir) as ev:
                res = ev.evaluate(tracks_dir)
        return {"scoring": "robmot eval (TrackEval Kitti2DBox, Car, 2D IoU)",
                "sequence": self.sequence, **res.combined.to_dict()}


def replay_of(scenario) -> Replay | None:
    """The Replay of a scenario whose source is kitti, else None."""
    if scenario.source_name != "kitti":
        return None
    # start-up: loads yaml, sim.truth.kitti
    from sim.run.sources import source_settings, truth_seed
    from sim.truth.kitti import make_source

    src = make_source(dict(source_settings(scenario)), where=scenario.where,
                      seed=truth_seed(scenario.seed), dt=scenario.dt, n_frames=scenario.n_frames)
    dc = src.dontcare_head_starts()
    rows: tuple = ()
    if dc["frame"].size:
        box = kitti_image_boxes(dc["xyz"], dc["lwh"], dc["yaw"], src.camera.calib,
                                src.camera.image_size)
        ok = (box[:, 2] > box[:, 0]) & (box[:, 3] > box[:, 1])     # in the image
        rows = tuple((int(f), *map(float, b)) for f, b in zip(dc["frame"][ok], box[ok],
                                                               strict=True))
    lab = src.labels
    rows_lab = lab.type != "DontCare"
    labelled = frozenset(zip(lab.frame[rows_lab].tolist(), lab.track_id[rows_lab].tolist(),
                             strict=True))
    return Replay(src.sequence, src.labels_file, src.calib_file.parent, src.camera.calib,
                  src.camera.image_size, rows, labelled)


# the older name of sim.io.camera.kitti_image_boxes (sim.run.replay.image_boxes), for older imports
image_boxes = kitti_image_boxes
