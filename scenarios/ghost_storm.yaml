# ghost_storm — the paper's ghost-track problem (Section 3.D): false detections that come in
# intermittent sequences of low-to-moderate scores at places with no vehicle, static or slowly
# moving, for several frames — exactly what a score threshold leaks or what blocks real
# low-score tracks. Around four real vehicles the detector emits about one new ghost sequence
# per frame, ten single-frame clutter boxes per frame and frequent duplicate boxes. Detector:
# SECOND, the one where the paper's validity mechanism gained most (MOTA +29 %).
name: ghost_storm
description: >
  Heavy ghost sequences, clutter and duplicates around four real vehicles (SECOND detector
  profile). Stresses the validity mechanism: ghost tracks confirmed and ghost frames reported,
  against confirmation latency of the real vehicles.
seed: 0
duration: 20.0        # [s]
dt: 0.1               # [s]
source:
  name: scripted
  ego: {start: [0.0, -1.75], heading_deg: 0, speed: 5.0}
  actors:
    - {id: 1, kind: car, start: [20.0, -1.75], speed: 6.0}
    - {id: 2, kind: car, start: [90.0, 1.75], heading_deg: 180, speed: 7.0}
    - {id: 3, kind: parked, start: [45.0, -4.6]}
    - {id: 4, kind: truck, start: [-10.0, 1.75], speed: 7.0,
       lane_changes: [{t: 6.0, offset: -3.5, duration: 4.0}]}
sensor: {range_max: 80.0, fov_deg: 360.0}
noise:
  profile: second
  ghost_birth_rate: 1.0      # [1/frame] new ghost sequences
  ghost_lifetime: 15.0       # [frames] mean
  ghost_appear_prob: 0.7
  ghost_speed_max: 1.5       # [m/s]
  clutter_rate: 10.0         # [1/frame]
  duplicate_prob: 0.15
tracker: {name: robmot, preset: second}
