"""What `robmot sim-to-real` (sim/cli/sim_to_real.py, its options and help) does around the
experiment, as a library: the run's detectors from names, folders, presets and profiles
(`detectors`), the command that regenerates the report (`command_line`), and the whole report
from detectors to files (`make_report`: the output folders checked before any work, run or
--from-work results, the report and its JSON). sim/experiments/sim_to_real.py is the
experiment itself. Bad input is one UserError naming the option (its flag) and the file.
"""
from __future__ import annotations

import json
import re
from collections.abc import Callable, Sequence
from pathlib import Path

from robmot.config import PRESETS
from sim.base.detectors import DETECTORS
from sim.base.errors import UserError
from sim.experiments.sim_to_real import (
    Detector,
    _shown,
    certificate_numbers,
    read_results,
    vendored_detector,
    visibility_table,
    write_report,
)
from sim.experiments.sim_to_real import run as sim_to_real
from sim.io.files import write_atomic
from sim.io.outdir import (
    REPORT,
    SIM_TO_REAL_WORK,
    adopt_hint,
    check_apart,
    check_claim,
    check_output_file,
    check_target,
)

VENDORED_DEFAULT = "casa,pointrcnn,pvrcnn,second"
REPORT_DEFAULT = "reports/sim_to_real"
_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_.-]*")


def pairs(values: Sequence[str], flag: str, names: Sequence[str]) -> dict[str, str]:
    """[NAME=]VALUE items -> {name: value}; a bare VALUE goes to every name in `names`."""
    out = {}
    for v in values:
        name, sep, rest = v.partition("=")
        if sep and _NAME.fullmatch(name):
            if not rest:
                raise UserError(f"{flag} {v}: expected NAME=VALUE with a value")
            out[name] = rest
        else:
            if not names:
                raise UserError(f"{flag} {v}: expected NAME=VALUE (no --detector NAME=DIR to "
                                "give it to)")
            out.update({n: v for n in names})
    return out


def detectors(vendored: str | None, own: Sequence[str] = (), presets: Sequence[str] = (),
              profiles: Sequence[str] = (), profiles_dir: str | Path | None = None,
              ) -> list[Detector]:
    """The run's detectors, as --detectors (`vendored`: a comma list, None: all four unless
    `own` is given), --detector (`own`: NAME=DIR or a bare vendored NAME), --preset and
    --profile ([NAME=]VALUE) and --profiles (`profiles_dir`) give them; one UserError naming
    the flag on bad input."""
    vend = [] if vendored is None and own else \
        [d.strip() for d in (vendored or VENDORED_DEFAULT).split(",") if d.strip()]
    if vendored is not None and not vend:
        raise UserError("--detectors: expected at least one detector, e.g. casa,second")
    folders: dict[str, str] = {}
    for item in own:
        name, sep, folder = item.partition("=")
        if not sep:
            if name in DETECTORS:
                vend.append(name)
                continue
            raise UserError(f"--detector {item}: expected NAME=DIR (a name of your own and the "
                            f"folder of its KITTI detection files), or a vendored name "
                            f"({', '.join(DETECTORS)})")
        if not _NAME.fullmatch(name) or not folder:
            raise UserError(f"--detector {item}: expected NAME=DIR, NAME letters, digits, '_', "
                            "'-' or '.' starting with a letter, and a folder")
        if name in DETECTORS:
            raise UserError(f"--detector {item}: {name!r} is a vendored detector's name; give "
                            "yours another (or give --detector {name} for the vendored one)")
        if name in folders:
            raise UserError(f"--detector {item}: {name!r} given twice")
        if not Path(folder).is_dir():
            raise UserError(f"{folder}: --detector {name}: detections folder not found")
        folders[name] = folder
    every = vend + list(folders)
    preset_of = pairs(presets, "--preset", list(folders))
    profile_of = pairs(profiles, "--profile", list(folders))
    for flag, given in (("--preset", preset_of), ("--profile", profile_of)):
        stray = [n for n in given if n not in every]
        if stray:
            raise UserError(f"{flag} {stray[0]}=...: no detector {stray[0]!r} in this run "
                            f"({', '.join(every)})")
    for name, f in profile_of.items():
        if not Path(f).is_file():
            raise UserError(f"{f}: --profile {name}: profile file not found")
    out = []
    for name in vend:
        d = vendored_detector(name, profiles_dir)
        out.append(Detector(d.name, d.detections, preset_of.get(name, d.preset),
                            profile_of.get(name, d.profile), vendored=True))
    for name, folder in folders.items():
        out.append(Detector(name, folder, preset_of.get(name, "casa"), profile_of.get(name)))
    for d in out:
        if d.preset not in PRESETS and not Path(d.preset).is_file():
            raise UserError(f"--preset {d.name}={d.preset}: neither a preset "
                            f"({', '.join(PRESETS)}) nor a preset file")
    return out


def command_line(out: str = REPORT_DEFAULT, vendored: str | None = None,
                 own: Sequence[str] = (), presets: Sequence[str] = (),
                 profiles: Sequence[str] = (), labels: str | None = None,
                 calib: str | None = None, sequences: str | None = None, seeds: int = 5,
                 in_sample: bool = True, effects: bool = True) -> str:
    """The command that regenerates the report (paths inside the repository relative),
    options as `detectors` and `make_report` take them."""
    cmd = "robmot sim-to-real" + ("" if out == REPORT_DEFAULT else f" --out {_shown(out)}")
    if vendored is not None and vendored != VENDORED_DEFAULT:
        cmd += f" --detectors {vendored}"
    for flag, values in (("--detector", own), ("--preset", presets), ("--profile", profiles)):
        for v in values:
            name, sep, rest = v.partition("=")
            cmd += f" {flag} " + (f"{name}={_shown(rest)}" if sep and "/" in rest else v)
    for flag, v in (("--labels", labels), ("--calib", calib), ("--sequences", sequences)):
        if v is not None:
            cmd += f" {flag} {_shown(v) if flag != '--sequences' else v}"
    if seeds != 5:
        cmd += f" --seeds {seeds}"
    if not in_sample:
        cmd += " --no-in-sample"
    if not effects:
        cmd += " --no-effects"
    return cmd


def make_report(dets: list[Detector], seeds: int, out: str, work: str, command: str,
                json_path: str | None = None, from_work: bool = False,
                profiles: str | None = None, in_sample: bool = True,
                workers: int | None = None, labels: str | None = None,
                calib: str | None = None, sequences: list[str] | None = None,
                effects: bool = True, progress: Callable[[str], None] | None = None,
                ) -> tuple[Path, dict]:
    """The report of `dets` into `out` (and every number as JSON into `json_path`), run into
    `work`, or with `from_work` from the results of the last run there (work/results.json);
    `command` is the one the report names. (The report's README, the results.)

    `out` and `work` are checked before any work: apart (not the same, not nested), `out` a
    report folder of ours or new, `work` a folder sim-to-real marked as its own or new."""
    check_apart(out, "--out", work, "--work")  # the same or nested: before any work
    check_target(Path(out), REPORT, "--out")        # before minutes of work
    if json_path is not None:
        check_output_file(Path(json_path), "--json")
    # --work is replaced piece by piece: only a folder it marked as its own, or a new one
    # (validate marks it once its own checks pass, before it writes there)
    if not from_work:
        check_claim(Path(work), SIM_TO_REAL_WORK, "--work", hint=adopt_hint(SIM_TO_REAL_WORK))
    if from_work:
        res = read_results(Path(work) / "results.json")
    else:
        res = sim_to_real(dets, seeds, profiles, work, in_sample=in_sample, workers=workers,
                          labels=labels, calib=calib, sequences=sequences, effects=effects,
                          progress=progress)
    vis = visibility_table() if labels is None and calib is None else None
    path = write_report(res, out, command, visibility=vis)
    if json_path is not None:
        write_atomic(Path(json_path), json.dumps(certificate_numbers(res, command), indent=1,
                                                 sort_keys=True, default=float) + "\n")
    return path, res
