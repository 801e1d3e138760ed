# dense_traffic — many vehicles close together: a six-lane road (three lanes each way) with 60
# random vehicles in the five lanes beside the ego's (cars, vans, trucks, buses; one speed per
# lane, seeded from the scenario seed), a leader and a follower in the ego's lane, parked cars
# along both kerbs. Vehicles in the near lanes hide those behind them, and the hiding changes
# every second as lanes move at different speeds. Stresses association with many close tracks,
# identity switches, partial visibility and re-identification after short mutual occlusions.
name: dense_traffic
description: >
  Sixty random vehicles on a six-lane road plus parked cars, all within tens of metres of a
  driving ego, hiding each other as lanes move at different speeds. Stresses association among
  close tracks (IDSW), partial occlusion and short-occlusion recovery.
seed: 0
duration: 20.0        # [s]
dt: 0.1               # [s]
source:
  name: scripted
  ego: {start: [0.0, -5.25], heading_deg: 0, speed: 11.0}     # middle eastbound lane
  actors:
    # the ego's own lane: a leader and a follower at the ego's speed
    - {id: 1, kind: car, start: [16.0, -5.25], speed: 11.0}
    - {id: 2, kind: van, start: [-13.0, -5.25], speed: 11.0}
    # parked along both kerbs
    - {id: 3, kind: parked, start: [30.0, -11.6]}
    - {id: 4, kind: parked, start: [36.0, -11.6]}
    - {id: 5, kind: van, start: [43.0, -11.7]}
    - {id: 6, kind: parked, start: [120.0, -11.6]}
    - {id: 7, kind: parked, start: [60.0, 11.6], heading_deg: 180}
    - {id: 8, kind: parked, start: [150.0, 11.6], heading_deg: 180}
  traffic:
    n: 60
    id_start: 100
    speed: [8.0, 14.0]          # [m/s] one speed per lane
    gap: [4.0, 25.0]            # [m] bumper to bumper
    kinds: {car: 0.75, van: 0.12, truck: 0.08, bus: 0.05}
    lanes:                      # eastbound beside the ego, then westbound
      - {start: [-110.0, -1.75], heading_deg: 0, length: 800.0}
      - {start: [-110.0, -8.75], heading_deg: 0, length: 800.0}
      - {start: [220.0, 1.75], heading_deg: 180, length: 800.0}
      - {start: [220.0, 5.25], heading_deg: 180, length: 800.0}
      - {start: [220.0, 8.75], heading_deg: 180, length: 800.0}
sensor: {range_max: 80.0, fov_deg: 360.0}
noise: {profile: casa}
tracker: {name: robmot, preset: casa}
