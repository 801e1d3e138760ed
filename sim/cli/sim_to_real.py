"""The simulated detector against the real one on KITTI val → reports/sim_to_real.

  robmot sim-to-real                                  # 4 detectors x 5 seeds, report
  robmot sim-to-real --detectors casa --seeds 2 --out my_report
  robmot sim-to-real --detector mine=path/to/dets --preset mine=pvrcnn --out mine_report

Each detector's profile (data/profiles, fitted on train-minus-val by `robmot fit-profile`)
replays every val sequence once per seed (the kitti_replay scenario); the replayed detections
and the real ones go through the same `robmot track` (robmot and robmot-code, appendix preset)
and `robmot eval`, and through the same detector statistics (recall by range bin and KITTI
occlusion level, score quantiles, false boxes a frame, false-box run lengths, D_t). The report
puts them side by side with mean ± 95 % interval over seeds, says which targets (|ΔHOTA| <= 2,
|ΔMOTA| <= 3, recall per range bin within 0.05) are met and which statistic a miss comes from,
and compares the sensor's visibility with KITTI's occlusion and truncation labels. A profile
fitted on any val sequence is refused. Replays and tracks stay in --work.

The effect certificate: every arm is also tracked with D_t and validity switched off (for
robmot and robmot-code) and by the peers castrack and ab3dmot (each with its own configuration
for the detector), and each effect, HOTA(on) − HOTA(off), is set real against the replays'
paired mean (met: within 1.0 HOTA point, and the same sign wherever the real one is >= 0.5).

Your own detector: --detector NAME=DIR (a folder of KITTI tracking detection files, one
NNNN.txt or NNNN.txt.gz per sequence; repeatable, mixed with the vendored names). Without
--profile its profile is fitted on train-minus-val of --labels, exactly as `robmot fit-profile`
fits (into --work/NAME/profile.yaml), then replayed, tracked, scored and reported as the four
vendored detectors are.
"""
from __future__ import annotations

import sys

from sim.base.errors import UserError


def add_arguments(p) -> None:
    p.add_argument("--detectors", default=None, metavar="LIST",
                   help="vendored detectors (files in data/kitti/detections, a profile in "
                        "--profiles; default all four, unless --detector is given)")
    p.add_argument("--detector", action="append", default=[], metavar="NAME=DIR",
                   help="a detector of your own: NAME (not a vendored one) and its folder of "
                        "KITTI detection files (repeatable); a bare vendored NAME adds that one")
    p.add_argument("--labels", default=None, metavar="DIR",
                   help="KITTI tracking label folder (default the vendored data/kitti/label_02)")
    p.add_argument("--calib", default=None, metavar="DIR",
                   help="KITTI calib folder with P2 (default the vendored data/kitti/calib)")
    p.add_argument("--preset", action="append", default=[], metavar="[NAME=]PRESET",
                   help="the tracker preset of detector NAME: a RobMOT preset name (robmot "
                        "track --preset) or a preset file (as `robmot tune` writes); without "
                        "NAME= for every --detector NAME=DIR. Default: a vendored detector's "
                        "own, casa for a new one. The peers take their shipped configuration "
                        "for the preset's detector (CasTrack's casa config for any other)")
    p.add_argument("--profile", action="append", default=[], metavar="[NAME=]FILE",
                   help="a fitted profile (robmot fit-profile) for detector NAME instead of "
                        "fitting one on train-minus-val; without NAME= for every --detector "
                        "NAME=DIR. Refused if fitted on any val sequence")
    p.add_argument("--sequences", default=None, metavar="LIST",
                   help="compare on these val sequences only, e.g. 0012,0014 (default all)")
    p.add_argument("--seeds", type=int, default=5, metavar="N", help="replays per detector "
                   "(seeds 0..N-1; default 5)")
    p.add_argument("--profiles", default=None, metavar="DIR",
                   help="folder of <detector>.yaml profiles (default data/profiles)")
    p.add_argument("--out", default="reports/sim_to_real", metavar="DIR",
                   help="report folder (README.md + PNG + effects.json; default "
                        "reports/sim_to_real)")
    p.add_argument("--work", default="out/sim_to_real", metavar="DIR",
                   help="replays, tracks and results.json (default out/sim_to_real)")
    p.add_argument("--json", default=None, metavar="FILE",
                   help="also write every number of the report (the certificate, the effects, "
                        "the statistics) as JSON")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="processes (default 2)")
    p.add_argument("--no-in-sample", action="store_true",
                   help="skip the replay of each profile's own fit sequences")
    p.add_argument("--from-work", action="store_true",
                   help="run nothing: write the report (and --json) again from the results of "
                        "the last run in --work (results.json)")
    p.add_argument("--no-effects", action="store_true",
                   help="track only robmot and robmot-code (no effect certificate)")



def run(args) -> int:
    # here, not at the top: the experiment's imports are slow (start-up of every command)
    from sim.experiments.sim_to_real_setup import command_line, detectors, make_report

    dets = detectors(args.detectors, args.detector, args.preset, args.profile, args.profiles)
    if args.seeds < 2:
        raise UserError(f"--seeds: expected >= 2 (an interval needs two), got {args.seeds}")
    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers: expected >= 1, got {args.workers}")
    seqs = None
    if args.sequences is not None:
        seqs = [s.strip() for s in args.sequences.split(",") if s.strip()]
        if not seqs:
            raise UserError("--sequences: expected a list, e.g. 0012,0014")
    cmd = command_line(args.out, args.detectors, args.detector, args.preset, args.profile,
                       args.labels, args.calib, args.sequences, args.seeds,
                       in_sample=not args.no_in_sample, effects=not args.no_effects)
    path, res = make_report(dets, args.seeds, args.out, args.work, cmd, json_path=args.json,
                            from_work=args.from_work, profiles=args.profiles,
                            in_sample=not args.no_in_sample, workers=args.workers,
                            labels=args.labels, calib=args.calib, sequences=seqs,
                            effects=not args.no_effects,
                            progress=lambda m: print(m, file=sys.stderr, flush=True))
    print(f"report: {path} ({res['seconds']:.0f} s)", file=sys.stderr)
    return 0
