# kitti_replay — a real KITTI tracking sequence replayed through the simulated detector: the
# truth is the sequence's labels (every labelled object, KITTI track ids, LiDAR frame, 10 Hz;
# pedestrians and cyclists only occlude), the sensor sees what the KITTI labeller saw (the left
# colour camera's field of view from P2 and the image width, range to the farthest labelled
# vehicle) with height-aware occlusion, and the run folder is written with the sequence's real
# calibration and each box's 2D projection, so `robmot track` and `robmot eval` score a replay
# exactly as they score a real detector's files. No ego poses exist here: the ego stays at the
# identity and the truth moves relative to it.
#   robmot run kitti_replay --seed 0 --out runs/k0001
#   robmot run kitti_replay --set source.sequence=0006 --set noise.profile=pointrcnn ...
name: kitti_replay
description: >
  A real KITTI sequence's labelled objects replayed through the simulated detector in the
  labelling camera's view, written as KITTI files with projected 2D boxes so that the official
  KITTI evaluation scores the replay as it scores the real detector. Measures how far the
  simulated detector, and a tracker on it, are from the real thing.
seed: 0
duration: null        # the sequence's own length
dt: 0.1               # [s] KITTI's 10 Hz
source: {name: kitti, sequence: "0001"}
sensor: {view: source, occlusion: height, detect_hidden: true}
noise: {profile: casa}   # the labelled fit of data/profiles/casa.yaml (train-minus-val)
tracker: {name: robmot, preset: casa}
