"""Fit a detector profile from KITTI labels and a real detector's files (never fit on val).

  robmot fit-profile --labels data/kitti/label_02 --detections data/kitti/detections/casa \\
      --out casa.yaml                                   # split train-minus-val by default
  robmot run kitti_replay --set noise.profile=casa.yaml --out runs/casa-0001

Detections are matched to the labelled vehicles (Car, Van, Truck, Tram) frame by frame as
`robmot calibrate` matches them (Hungarian on BEV centre distance, pairs within --gate m), and the
profile holds what a tracker is sensitive to: P(detected | range, visible fraction) with the
detector's crop and a persistence, the true-positive score distribution by range and
visibility, D_t and its range dependence, size and yaw noise, false boxes a frame with their
place and scores, their persistence (ghost runs: births, lengths, appear probability),
duplicates, and the detector's head start before a label track begins (the share of Car label
tracks the tracker already holds when their label starts, and its length, by range). The
numbers, and where they came from, are written as readable YAML
(sim/sensor/fitted.py describes every field; sim/fit/ every fit). Bad input —
no matched pairs, a sequence of the split without detections, unreadable files — is one line,
exit 2.
"""
from __future__ import annotations

import sys
from pathlib import Path

from sim.base.errors import UserError
from sim.base.paths import REPO_ROOT


def add_arguments(p) -> None:
    p.add_argument("--labels", metavar="DIR", help="folder of KITTI label files (required "
                   "unless --derive-virconv)")
    p.add_argument("--detections", metavar="DIR",
                   help="folder of the detector's KITTI files, same sequence names")
    p.add_argument("--derive-virconv", metavar="PVRCNN.yaml", default=None,
                   help="instead of fitting: derive VirConv's profile from a PV-RCNN profile "
                        "(VirConv has no detections here; see sim/fit/profile.py)")
    p.add_argument("--calib", metavar="DIR", default=None,
                   help="KITTI calib folder with P2 (default: the vendored data/kitti/calib)")
    p.add_argument("--split", default="train-minus-val", metavar="SPLIT",
                   help="sequences to fit on: train-minus-val (default), training, val or a "
                        "list 0000,0002 (validate on others than you fit on)")
    p.add_argument("--out", required=True, metavar="FILE.yaml", help="profile file to write")
    p.add_argument("--name", default=None, help="profile name (default: the detections folder's)")
    p.add_argument("--gate", type=float, default=2.0, metavar="M",
                   help="largest BEV centre distance of a matched pair [m] (default 2.0)")
    p.add_argument("--link-gate", type=float, default=1.5, metavar="M",
                   help="false boxes of consecutive frames within this are one run [m] "
                        "(default 1.5)")
    p.add_argument("--max-gap", type=int, default=2, metavar="N",
                   help="frames a run may miss between two of its boxes (default 2)")
    p.add_argument("--head-start-preset", default=None, metavar="PRESET",
                   help="tracker preset the head start is linked with (default: the profile's "
                        "name when it names a preset, e.g. casa; 'none': no head_start section)")


def run(args) -> int:
    # here: start-up of every command (loads numpy, scipy, numba, yaml)
    from sim.fit.profile import fit_profile
    from sim.sensor.fitted import write_profile

    out = Path(args.out)
    if out.suffix not in (".yaml", ".yml"):
        raise UserError(f"{out}: --out expected a .yaml file")
    # here: start-up of every command (loads numpy)
    from sim.io.outdir import check_distinct, check_output_file

    check_output_file(out, "--out")      # a folder or an unwritable place: before the fit
    check_distinct({"--out": out}, {"--derive-virconv": args.derive_virconv})
    if args.derive_virconv:
        # here: start-up of every command (loads numpy, scipy, numba, yaml)
        from sim.fit.profile import derive_virconv
        from sim.sensor.fitted import read_profile

        pv = read_profile(args.derive_virconv)
        if pv.source.get("derived_from") or pv.name == "virconv":
            raise UserError(f"{args.derive_virconv}: --derive-virconv takes a fitted PV-RCNN "
                            f"profile; this one is already derived (profile {pv.name!r}, "
                            f"derived from {pv.source.get('derived_from') or '?'})")
        prof = derive_virconv(pv)
        write_profile(out, prof)
        print(f"derived 'virconv' from {args.derive_virconv} -> {out}")
        return 0
    if not args.labels or not args.detections:
        raise UserError("--labels and --detections are required (or --derive-virconv FILE)")
    command = "robmot fit-profile " + " ".join(_shown_args(sys.argv[2:] if len(sys.argv) > 2
                                                            else []))
    prof, rep = fit_profile(args.labels, args.detections, args.calib, args.split, args.name,
                            args.gate, args.link_gate, args.max_gap, command=command.strip(),
                            head_start_preset=False if args.head_start_preset == "none"
                            else args.head_start_preset)
    write_profile(out, prof)
    from sim.fit.summary import summary  # here: start-up (loads the sensor, numba)

    print(summary(prof, rep["seconds"], out))
    return 0


def _shown_args(argv):
    """The command line as given, with paths shown relative to the repository when inside."""
    out = []
    for a in argv:
        p = Path(a)
        if p.is_absolute():
            try:
                a = str(p.resolve().relative_to(REPO_ROOT.resolve()))
            except ValueError:
                a = p.name
        out.append(a)
    return out
