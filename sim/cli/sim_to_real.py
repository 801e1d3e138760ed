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

import json
import re
import sys
from pathlib import Path

from sim.base.detectors import DETECTORS
from sim.base.errors import UserError

VENDORED_DEFAULT = "casa,pointrcnn,pvrcnn,second"
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_.-]*")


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


def _pairs(values, flag: str, names) -> dict:
    """[NAME=]VALUE items -> {name: value}; a bare VALUE goes to every name in `names`."""
    out = {}
    for v in values:
        name, sep, rest = v.partition("=")
        if sep and _NAME.fullmatch(name):
            if not rest:
                raise _error(f"{flag} {v}: expected NAME=VALUE with a value")
            out[name] = rest
        else:
            if not names:
                raise _error(f"{flag} {v}: expected NAME=VALUE (no --detector NAME=DIR to "
                             "give it to)")
            out.update({n: v for n in names})
    return out


def _error(msg: str):
    return UserError(msg)


def detectors_of(args) -> list:
    """The run's detectors (sim.experiments.sim_to_real.Detector) from --detectors,
    --detector, --preset and --profile; one UserError naming the flag on bad input."""
    # here: start-up of every command (loads numpy, scipy, numba, yaml)
    from sim.experiments.sim_to_real import Detector, vendored_detector

    vend = [] if args.detectors is None and args.detector else \
        [d.strip() for d in (args.detectors or VENDORED_DEFAULT).split(",") if d.strip()]
    if args.detectors is not None and not vend:
        raise _error("--detectors: expected at least one detector, e.g. casa,second")
    own: dict[str, str] = {}
    for item in args.detector:
        name, sep, folder = item.partition("=")
        if not sep:
            if name in DETECTORS:
                vend.append(name)
                continue
            raise _error(f"--detector {item}: expected NAME=DIR (a name of your own and the "
                         f"folder of its KITTI detection files), or a vendored name "
                         f"({', '.join(DETECTORS)})")
        if not _NAME.fullmatch(name) or not folder:
            raise _error(f"--detector {item}: expected NAME=DIR, NAME letters, digits, '_', "
                         "'-' or '.' starting with a letter, and a folder")
        if name in DETECTORS:
            raise _error(f"--detector {item}: {name!r} is a vendored detector's name; give "
                         "yours another (or give --detector {name} for the vendored one)")
        if name in own:
            raise _error(f"--detector {item}: {name!r} given twice")
        if not Path(folder).is_dir():
            raise _error(f"{folder}: --detector {name}: detections folder not found")
        own[name] = folder
    every = vend + list(own)
    presets = _pairs(args.preset, "--preset", list(own))
    profiles = _pairs(args.profile, "--profile", list(own))
    for flag, given in (("--preset", presets), ("--profile", profiles)):
        stray = [n for n in given if n not in every]
        if stray:
            raise _error(f"{flag} {stray[0]}=...: no detector {stray[0]!r} in this run "
                         f"({', '.join(every)})")
    for name, f in profiles.items():
        if not Path(f).is_file():
            raise _error(f"{f}: --profile {name}: profile file not found")
    out = []
    for name in vend:
        d = vendored_detector(name, args.profiles)
        out.append(Detector(d.name, d.detections, presets.get(name, d.preset),
                            profiles.get(name, d.profile), vendored=True))
    for name, folder in own.items():
        out.append(Detector(name, folder, presets.get(name, "casa"), profiles.get(name)))
    from robmot.config import PRESETS  # here: start-up of every command (loads numpy)

    for d in out:
        if d.preset not in PRESETS and not Path(d.preset).is_file():
            raise _error(f"--preset {d.name}={d.preset}: neither a preset ({', '.join(PRESETS)}) "
                         "nor a preset file")
    return out


def run(args) -> int:
    # here, not at the top: the experiment's imports are slow (start-up of every command)
    from sim.base.errors import UserError
    from sim.experiments.sim_to_real import certificate_numbers, visibility_table, write_report
    from sim.experiments.sim_to_real import run as sim_to_real

    dets = detectors_of(args)
    if args.seeds < 2:
        raise UserError(f"--seeds: expected >= 2 (an interval needs two), got {args.seeds}")
    if args.workers is not None and args.workers < 1:
        raise UserError(f"--workers: expected >= 1, got {args.workers}")
    seqs = None
    if args.sequences is not None:
        seqs = [s.strip() for s in args.sequences.split(",") if s.strip()]
        if not seqs:
            raise UserError("--sequences: expected a list, e.g. 0012,0014")
    # here: start-up of every command (loads numpy)
    from sim.io.outdir import (
        REPORT,
        SIM_TO_REAL_WORK,
        adopt_hint,
        check_apart,
        check_claim,
        check_output_file,
        check_target,
    )

    check_apart(args.out, "--out", args.work, "--work")  # the same or nested: before any work
    check_target(Path(args.out), REPORT, "--out")        # before minutes of work
    if args.json is not None:
        check_output_file(Path(args.json), "--json")
    # --work is replaced piece by piece: only a folder it marked as its own, or a new one
    # (validate marks it once its own checks pass, before it writes there)
    if not args.from_work:
        check_claim(Path(args.work), SIM_TO_REAL_WORK, "--work",
                    hint=adopt_hint(SIM_TO_REAL_WORK))
    if args.from_work:
        # here: start-up of every command (loads numpy, scipy, numba, yaml)
        from sim.experiments.sim_to_real import read_results

        res = read_results(Path(args.work) / "results.json")
    else:
        res = sim_to_real(dets, args.seeds, args.profiles, args.work,
                          in_sample=not args.no_in_sample, workers=args.workers,
                          labels=args.labels, calib=args.calib, sequences=seqs,
                          effects=not args.no_effects,
                          progress=lambda m: print(m, file=sys.stderr, flush=True))
    vis = visibility_table() if args.labels is None and args.calib is None else None
    cmd = _command(args)
    path = write_report(res, args.out, cmd, visibility=vis)
    if args.json is not None:
        from sim.io.files import write_atomic  # here: start-up of every command (loads numpy)

        write_atomic(Path(args.json), json.dumps(certificate_numbers(res, cmd), indent=1,
                                                 sort_keys=True, default=float) + "\n")
    print(f"report: {path} ({res['seconds']:.0f} s)", file=sys.stderr)
    return 0


def _command(args) -> str:
    """The command that regenerates the report (paths inside the repository relative)."""
    # here: start-up of every command (loads numpy, scipy, numba, yaml)
    from sim.experiments.sim_to_real import _shown

    cmd = "robmot sim-to-real" + ("" if args.out == "reports/sim_to_real" else
                                  f" --out {_shown(args.out)}")
    if args.detectors is not None and args.detectors != VENDORED_DEFAULT:
        cmd += f" --detectors {args.detectors}"
    for flag, values in (("--detector", args.detector), ("--preset", args.preset),
                         ("--profile", args.profile)):
        for v in values:
            name, sep, rest = v.partition("=")
            cmd += f" {flag} " + (f"{name}={_shown(rest)}" if sep and "/" in rest else v)
    for flag, v in (("--labels", args.labels), ("--calib", args.calib),
                    ("--sequences", args.sequences)):
        if v is not None:
            cmd += f" {flag} {_shown(v) if flag != '--sequences' else v}"
    if args.seeds != 5:
        cmd += f" --seeds {args.seeds}"
    if args.no_in_sample:
        cmd += " --no-in-sample"
    if args.no_effects:
        cmd += " --no-effects"
    return cmd

