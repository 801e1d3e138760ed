"""Estimate a detector's localisation noise D_t the paper's way, as a preset fragment.

Detections are matched to truth boxes frame by frame (Hungarian assignment on BEV centre
distance in the LiDAR x/y plane; pairs farther apart than --gate metres are not matched).
Over all N matched pairs, per axis (paper, eq. process_noise_eq):

    mu_x      = 1/N · sum (x_gt - x_det)
    sigma_x^2 = 1/N · sum ((x_gt - x_det) - mu_x)^2      (population variance)

and likewise for y. D_t = diag(sigma_x^2, sigma_y^2) goes into the tracker as dt_var_x /
dt_var_y. Both folders hold KITTI files NNNN.txt (any layout robmot reads); sequences are
paired by file name. Truth rows of other types (DontCare included) are ignored.

--by-range estimates the same variances per range bin of the truth box (BEV distance to the
LiDAR) and fits sigma^2(r) = a + b r^2 per axis (maximum likelihood of zero-mean Gaussian
residuals, a, b >= 0), printed with the measured / modelled ratio per bin, as a preset fragment
for the tracker's `dt_model: range` (docs/tracker.md).
"""
from __future__ import annotations

from sim.base.errors import UserError

# the library's names, re-exported for older imports (`from sim.cli.calibrate import
# estimate`): looked up in sim.fit.calibrate when asked for (__getattr__), not imported here,
# because sim.fit loads scipy.optimize (about 2 s) and every `robmot ...`, `robmot --help`
# too, imports this module to build its parser
_LIBRARY = ("RANGE_EDGES_M", "NoiseEstimate", "RangeNoise", "_fit_variance", "_select",
            "calibrate_folders", "estimate", "estimate_by_range", "match_frame",
            "matched_pairs")


def __getattr__(name: str):
    if name in _LIBRARY:
        # here: start-up of every command (sim.fit loads scipy.optimize), see _LIBRARY
        import sim.fit.calibrate

        return getattr(sim.fit.calibrate, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
    p.add_argument("--by-range", action="store_true",
                   help="D_t per range bin (0-10-...-60-80-inf m) and a fitted model "
                        "sigma^2(r) = a + b r^2 per LiDAR axis, with its residuals per bin")
    p.add_argument("--split", default=None, metavar="SPLIT",
                   help="only these KITTI sequences: val, train-minus-val, training or a list "
                        "0001,0006 (default: every sequence in both folders)")


def run(args) -> int:
    # here: start-up of every command (sim.fit loads scipy.optimize), see _LIBRARY
    from sim.fit.calibrate import calibrate_folders

    types = tuple(t.strip() for t in args.types.split(",") if t.strip())
    if not types:
        raise UserError("--types: expected at least one type name, e.g. Car,Van")
    est, seqs = calibrate_folders(args.truth, args.detections, args.calib, args.gate, types,
                                  args.min_score, args.split, args.by_range)
    what = f"split {args.split}, " if args.split else ""
    print(est.fragment(f" ({what}{len(seqs)} sequences, gate {args.gate:g} m, types "
                       f"{','.join(types)})"))
    return 0
