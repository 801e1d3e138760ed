"""The tracker library stays lean: `import robmot` and a tracking run import none of the
testbed's heavy extras (simulators, evaluation, recording, plotting, clusters, data frames).

Each check runs in a fresh interpreter, so what other tests imported does not count.
"""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

# top-level packages robmot must never pull in (the testbed `sim` and its dependencies)
HEAVY = ("sim", "trackeval", "libsumo", "traci", "sumolib", "highway_env", "gymnasium",
         "rerun", "ray", "matplotlib", "pyarrow", "optuna", "pandas")

_PROBE = """
import json, sys
heavy = set(json.loads(sys.argv[1]))
loaded = lambda: sorted({name.partition(".")[0] for name in sys.modules} & heavy)
import numpy as np
import robmot
after_import = loaded()
# two cars over 10 frames, both detected every frame
frame = np.repeat(np.arange(10), 2)
xyz = np.zeros((20, 3))
xyz[:, 0] = np.tile([10.0, 30.0], 10) + 0.5 * frame
xyz[:, 1] = np.tile([-2.0, 3.0], 10)
lwh = np.tile([4.2, 1.8, 1.6], (20, 1))
yaw, score = np.zeros(20), np.full(20, 5.0)
rows = robmot.track_sequence(frame, xyz, lwh, yaw, score, robmot.preset("casa"),
                             backend=sys.argv[2])
tracker = robmot.Tracker(robmot.preset("casa"), backend=sys.argv[2])
for t in range(10):
    k = frame == t
    tracks = tracker.step(robmot.Detections(xyz[k], lwh[k], yaw[k], score[k]))
print(json.dumps({"after_import": after_import, "after_tracking": loaded(),
                  "rows": len(rows), "tracks": rows.n_tracks, "live": len(tracks)}))
"""


@pytest.mark.parametrize("backend", ["auto", "numpy"])
def test_robmot_imports_none_of_the_testbeds_extras(backend):
    out = subprocess.run([sys.executable, "-c", _PROBE, json.dumps(HEAVY), backend],
                         capture_output=True, text=True, check=True, cwd=str(ROOT))
    got = json.loads(out.stdout)
    assert got["after_import"] == []
    assert got["after_tracking"] == []
    assert (got["rows"], got["tracks"], got["live"]) == (20, 2, 2)   # it did track
