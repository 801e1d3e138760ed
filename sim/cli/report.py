"""Write the Markdown + PNG report of a finished study.

  robmot report runs/demo                                  # runs/demo/report.md + fig_*.png
  robmot report runs/flagship_dt --publish reports/dt_ablation   # also README.md + PNGs there

DIR is the --out folder of `robmot study` (it holds results.parquet). The report shows mean ±
95 % t-intervals over seeds: the paper's ablation tables when the study has their shape,
tracker switches, drift and re-identification vs occlusion length, HOTA/MOTA vs noise σ, MOTA
and ghosts vs ghost rate, MOTA per range bin, a per-tracker summary and every tracker's paired
differences against the reference tracker (the first of the study's `trackers:`, paired by
scenario, parameters and seed; drift flagged when the two cover very different shares of the
hidden frames); a figure whose columns the table lacks is skipped with a line saying why.
Rates are in percent ([%] in headers and axis labels); a results table written when rates
were fractions (no robmot.units metadata) is converted when read. `robmot study` writes the
report itself at the end of every study.
"""
from __future__ import annotations

import sys


def add_arguments(p) -> None:
    p.add_argument("dir", metavar="DIR", help="study folder (the --out of `robmot study`)")
    p.add_argument("--publish", metavar="FOLDER", default=None,
                   help="also write FOLDER/README.md and the PNGs there (e.g. a reports/ "
                        "folder to commit), headed by the command that regenerates it")
    p.add_argument("--occlusion-key", metavar="KEY", default=None,
                   help="the swept parameter that sets the occlusion length (default: found "
                        "by name: contains 'occlu'/'hidden' or ends in '.wait')")


def run(args) -> int:
    from sim.report import write_report  # here: start-up of every command

    path = write_report(args.dir, publish=args.publish, occlusion_key=args.occlusion_key)
    print(f"report: {path}" + (f" (published to {args.publish})" if args.publish else ""),
          file=sys.stderr)
    return 0
