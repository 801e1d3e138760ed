# distant_objects — the paper's Waymo > 50 m case: vehicles 50-100 m from the ego, where a
# LiDAR detector sees few points, detects intermittently and scores low (scores fall with
# range on each detector's native scale). The ego drives on a straight three-lane road; the
# vehicles ahead keep roughly their distance (same speed), one closes in slowly, one pulls
# away, one parks at 90 m, and oncoming traffic passes at long range. A score threshold drops
# these detections; the multi-stage gate and validity score are meant to keep them.
name: distant_objects
description: >
  Vehicles held at 50-100 m ahead of a driving ego (plus a parked one and distant oncoming
  traffic), with the sensor's range fall-off making detections sparse and low-scoring.
  Stresses confirmation of low-score legitimate tracks and tracking through sparse detections.
seed: 0
duration: 20.0        # [s]
dt: 0.1               # [s]
source:
  name: scripted
  ego: {start: [0.0, 0.0], heading_deg: 0, speed: 12.0}
  actors:
    - {id: 1, kind: car, start: [55.0, 0.0], speed: 12.0}
    - {id: 2, kind: car, start: [68.0, 3.5], speed: 12.0}
    - {id: 3, kind: van, start: [80.0, -3.5], speed: 12.0}
    - {id: 4, kind: truck, start: [95.0, 0.0], speed: 12.0}
    - {id: 5, kind: car, start: [100.0, 3.5], speed: 11.0}     # closes in from 100 m to 80 m
    - {id: 6, kind: car, start: [60.0, -3.5], speed: 13.0}     # pulls away from 60 m to 80 m
    - {id: 7, kind: parked, start: [330.0, -6.5]}              # ~90 m ahead at t = 20 s
    - {id: 8, kind: car, start: [400.0, 7.0], heading_deg: 180, speed: 12.0}   # oncoming
    - {id: 9, kind: bus, start: [520.0, 7.0], heading_deg: 180, speed: 10.0}
sensor: {range_max: 100.0, fov_deg: 360.0}
noise: {profile: casa}
tracker: {name: robmot, preset: casa}
