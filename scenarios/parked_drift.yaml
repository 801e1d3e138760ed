# parked_drift — the paper's drift case (Figs. 1 and 4): parked cars seen through noisy
# detector boxes. A parked car does not move, but its detections tremble around it (the
# detector's D_t jitter); a Kalman filter that trusts them learns an illusory velocity and,
# once the car is hidden, its coasting estimate drifts away. Here the ego drives down a street
# lined with parked cars, waits at a stop line while an oncoming bus and a truck pass between it
# and the left kerb, then drives on past a side street walled by two buildings. Parked cars are
# hidden by the bus/truck, by the parked van and each other at grazing angles, and by the
# buildings, then come back into view: the tracker must keep them where they are.
name: parked_drift
description: >
  Parked cars with detector jitter on both kerbs of a street; the ego drives past and waits at a
  stop line while a bus and a truck pass, so parked cars are hidden (by traffic, a parked van,
  each other, buildings) for a while and reappear. Stresses state-estimation drift of
  stationary, coasting tracks and re-identification after occlusion.
seed: 0
duration: 30.0        # [s]
dt: 0.1               # [s]
source:
  name: scripted
  ego:                                  # right-hand traffic, ego lane y = -1.75
    start: [-40.0, -1.75]
    heading_deg: 0
    speed: 6.0                          # [m/s]
    stops:
      - {t: 4.0, decel: 2.0, wait: 6.0, accel: 1.0}   # waits at a stop line at x = -7
  actors:
    # right kerb (y = -4.6), facing the ego's direction
    - {id: 1, kind: parked, start: [8.0, -4.6]}
    - {id: 2, kind: parked, start: [14.0, -4.6]}
    - {id: 3, kind: van, start: [21.0, -4.7]}          # a parked van hides what is behind it
    - {id: 4, kind: parked, start: [27.5, -4.6]}
    - {id: 5, kind: parked, start: [33.5, -4.6]}
    - {id: 6, kind: parked, start: [40.0, -4.6]}
    # left kerb (y = +4.6), facing the other way
    - {id: 7, kind: parked, start: [2.0, 4.6], heading_deg: 180}
    - {id: 8, kind: parked, start: [8.5, 4.6], heading_deg: 180}
    - {id: 9, kind: parked, start: [20.0, 4.6], heading_deg: 180}
    - {id: 10, kind: parked, start: [26.0, 4.6], heading_deg: 180}
    - {id: 11, kind: parked, start: [40.0, 4.6], heading_deg: 180}
    # side street at x = 50 going north, between two buildings: visible only from the crossing
    - {id: 12, kind: parked, start: [48.2, 14.0], heading_deg: 90}
    - {id: 13, kind: parked, start: [48.2, 20.0], heading_deg: 90}
    - {id: 14, kind: parked, start: [51.8, 26.0], heading_deg: -90}
    # oncoming traffic passing between the ego and the left kerb while the ego waits
    - {id: 20, kind: bus, start: [120.0, 1.75], heading_deg: 180, speed: 9.0, spawn: 2.0}
    - {id: 21, kind: truck, start: [120.0, 1.75], heading_deg: 180, speed: 9.0, spawn: 7.0}
    - {id: 22, kind: car, start: [-60.0, -1.75], speed: 9.0, spawn: 20.0,
       stops: [{t: 22.0, decel: 3.0, wait: 1.0, accel: 1.5}]}
occluders:
  - {kind: building, polygon: [[30.0, 7.0], [46.0, 7.0], [46.0, 40.0], [30.0, 40.0]]}
  - {kind: building, polygon: [[54.0, 7.0], [75.0, 7.0], [75.0, 40.0], [54.0, 40.0]]}
sensor: {range_max: 80.0, fov_deg: 360.0}
noise: {profile: casa}
tracker: {name: robmot, preset: casa}
