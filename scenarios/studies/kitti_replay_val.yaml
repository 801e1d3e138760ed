# kitti_replay_val — the simulated detectors on KITTI val: every val sequence replayed through
# each labelled profile (scenarios/kitti_replay.yaml: the labels as truth, the labelling
# camera's view, height-aware occlusion), RobMOT with each detector's preset, 5 seeds. Each run
# folder's metrics.json also holds the official KITTI evaluation of its tracks (`kitti`), and
# its detections are KITTI files with projected 2D boxes for `robmot track` and `robmot eval`.
# The validation against the real detectors, scored as a whole split with both variants, is
# `robmot sim-to-real` (reports/sim_to_real); this study is the testbed's own view of the same
# replays (BEV metrics, drift, ghosts, latency per sequence).
#   robmot study scenarios/studies/kitti_replay_val.yaml --out runs/kitti_replay_val \
#     && robmot report runs/kitti_replay_val
name: kitti_replay_val
description: >
  The four labelled detector profiles replayed on the eleven KITTI val sequences (labels as
  truth, the camera's view), RobMOT with each preset, 5 seeds: the testbed's metrics on real
  scenes with simulated detections.
scenarios: [kitti_replay]
trackers: [robmot]
seeds: {count: 5, start: 0}
grid:
  source.sequence: ["0001", "0006", "0008", "0010", "0012", "0013", "0014", "0015", "0016",
                    "0018", "0019"]
  noise.profile: [casa, pointrcnn, pvrcnn, second]
couple: {noise.profile: tracker.preset}
