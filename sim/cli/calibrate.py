"""Estimate a detector's localisation noise D_t the paper's way, as a preset fragment.

Detections are matched to truth boxes frame by frame (Hungarian assignment on BEV centre
distance in the LiDAR x/y plane; pairs farther apart than --gate metres are not matched).
Over all N matched pairs, per axis (paper, eq. process_noise_eq):

    mu_x      = 1/N · sum (x_gt - x_det)
    sigma_x^2 = 1/N · sum ((x_gt - x_det) - mu_x)^2      (population variance)

and likewise for y. D_t = diag(sigma_x^2, sigma_y^2) goes into the tracker as dt_var_x /
dt_var_y. Both folders hold KITTI files NNNN.txt (any layout robmot reads); sequences are
paired by file name. Truth rows of other types (DontCare included) are ignored.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sim.errors import UserError


def add_arguments(p) -> None:
    p.add_argument("--truth", required=True, metavar="DIR", help="folder of KITTI label files")
    p.add_argument("--detections", required=True, metavar="DIR",
                   help="folder of the detector's KITTI files, same sequence names")
    p.add_argument("--calib", metavar="DIR", help="KITTI calib folder (camera -> LiDAR); "
                   "without it the camera axes at the sensor origin")
    p.add_argument("--gate", type=float, default=2.0, metavar="M",
                   help="largest BEV centre distance of a matched pair [m] (default 2.0)")
    p.add_argument("--types", default="Car", metavar="LIST",
                   help="comma-separated object types kept in truth and detections "
                   "(default Car; e.g. Car,Van)")
    p.add_argument("--min-score", type=float, default=None, metavar="S",
                   help="ignore detections scoring below S (default: keep all)")
    p.add_argument("--split", default=None, metavar="SPLIT",
                   help="only these KITTI sequences: val, train-minus-val, training or a list "
                        "0001,0006 (default: every sequence in both folders)")


@dataclass(frozen=True)
class NoiseEstimate:
    """Per-axis mean and population variance of truth - detection over matched pairs."""

    mu_x: float
    mu_y: float
    var_x: float     # sigma_x^2 [m^2] -> dt_var_x
    var_y: float     # sigma_y^2 [m^2] -> dt_var_y
    pairs: int

    def fragment(self, note: str = "") -> str:
        lines = [f"# D_t per the paper's eq. process_noise_eq over {self.pairs} matched pairs"
                 f"{note}; mu is truth - detection [m]",
                 f"dt_var_x: {self.var_x:.6f}",
                 f"dt_var_y: {self.var_y:.6f}",
                 f"# mu_x: {self.mu_x:.6f}",
                 f"# mu_y: {self.mu_y:.6f}",
                 f"# pairs: {self.pairs}"]
        return "\n".join(lines)


def match_frame(truth_xy: np.ndarray, det_xy: np.ndarray, gate: float):
    """Hungarian assignment on BEV distance; (truth_idx, det_idx) of pairs within the gate."""
    from scipy.optimize import linear_sum_assignment

    if truth_xy.shape[0] == 0 or det_xy.shape[0] == 0:
        return np.zeros(0, np.intp), np.zeros(0, np.intp)
    d = np.linalg.norm(truth_xy[:, None, :] - det_xy[None, :, :], axis=2)
    # pairs beyond the gate cost more than any feasible set, so they are taken only when
    # nothing else is left, and then dropped
    cost = np.where(d <= gate, d, gate * (1 + d.shape[0] + d.shape[1]) + d)
    ti, di = linear_sum_assignment(cost)
    ok = d[ti, di] <= gate
    return ti[ok], di[ok]


def residuals(truth, dets, gate: float) -> np.ndarray:
    """(N,2) truth - detection in x/y over all matched pairs of one sequence (LidarBoxes)."""
    out = []
    t_order, d_order = np.argsort(truth.frame, kind="stable"), np.argsort(dets.frame, kind="stable")
    t_fr, d_fr = truth.frame[t_order], dets.frame[d_order]
    t_xy, d_xy = truth.xyz[t_order, :2], dets.xyz[d_order, :2]
    for f in np.intersect1d(t_fr, d_fr):
        ta, tb = np.searchsorted(t_fr, [f, f + 1])
        da, db = np.searchsorted(d_fr, [f, f + 1])
        ti, di = match_frame(t_xy[ta:tb], d_xy[da:db], gate)
        out.append(t_xy[ta:tb][ti] - d_xy[da:db][di])
    return np.concatenate(out) if out else np.zeros((0, 2))


def estimate(res: np.ndarray) -> NoiseEstimate:
    """The paper's mu and population sigma^2 per axis."""
    n = res.shape[0]
    if n == 0:
        raise UserError("no detection matched a truth box within the gate: nothing to estimate")
    mu = res.mean(axis=0)
    var = ((res - mu) ** 2).mean(axis=0)       # 1/N, not 1/(N-1): the paper's equation
    return NoiseEstimate(float(mu[0]), float(mu[1]), float(var[0]), float(var[1]), n)


def _select(boxes, types: set[str], min_score):
    from sim.io.kitti import LidarBoxes

    keep = np.isin(boxes.type, list(types))
    if min_score is not None:
        keep &= ~(boxes.score < min_score)
    return LidarBoxes(boxes.frame[keep], boxes.track_id[keep], boxes.type[keep],
                      boxes.xyz[keep], boxes.lwh[keep], boxes.yaw[keep], boxes.score[keep],
                      boxes.bbox2d[keep])


def calibrate_folders(truth_dir, det_dir, calib_dir=None, gate=2.0, types=("Car",),
                      min_score=None, split=None) -> tuple[NoiseEstimate, list[str]]:
    """Estimate over every sequence present in both folders (and in `split`, a split name or
    list as `robmot eval --split` takes, when given); returns (estimate, sequences)."""
    from sim.io.kitti import load_sequence, sequence_files, sequence_name

    if not gate > 0:
        raise UserError(f"--gate: expected a distance > 0 m, got {gate}")
    if calib_dir is not None and not Path(calib_dir).is_dir():
        raise UserError(f"{calib_dir}: calibration folder not found")
    truth_files = {sequence_name(p): p for p in sequence_files(truth_dir, "truth")}
    det_files = {sequence_name(p): p for p in sequence_files(det_dir, "detections")}
    common = sorted(set(truth_files) & set(det_files))
    if split is not None:
        from sim.eval.splits import resolve_split

        common = [c for c in common if c in resolve_split(split, list(truth_files), str(truth_dir))]
    if not common:
        raise UserError(f"{truth_dir} and {det_dir}: no sequence NNNN.txt in both folders")
    types = set(types)
    res = []
    for name in common:
        _, truth, _ = load_sequence(truth_files[name], calib_dir)
        _, dets, _ = load_sequence(det_files[name], calib_dir)
        res.append(residuals(_select(truth, types, None), _select(dets, types, min_score), gate))
    return estimate(np.concatenate(res)), common


def run(args) -> int:
    types = tuple(t.strip() for t in args.types.split(",") if t.strip())
    if not types:
        raise UserError("--types: expected at least one type name, e.g. Car,Van")
    est, seqs = calibrate_folders(args.truth, args.detections, args.calib, args.gate, types,
                                  args.min_score, args.split)
    what = f"split {args.split}, " if args.split else ""
    print(est.fragment(f" ({what}{len(seqs)} sequences, gate {args.gate:g} m, types "
                       f"{','.join(types)})"))
    return 0
