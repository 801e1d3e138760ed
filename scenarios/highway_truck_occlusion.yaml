name: highway_truck_occlusion
description: >-
  A three-lane highway-env motorway (highway-v0) with traffic, 15 % of it trucks. The ego
  cruises at 22 m/s in the left lane with a 12 m truck beside it in the middle lane; a car in
  the right lane, slowly overtaking the truck on the inside, starts in view behind the truck,
  disappears behind it for about nine seconds and reappears ahead of it. Stresses a track
  coasting through a long occlusion by another vehicle at short range, with the occluder
  itself tracked, then re-identified.
seed: 0
duration: 25.0        # [s]
dt: 0.1               # [s]
source:
  name: highway
  env: highway-v0
  config: {lanes_count: 3, vehicles_count: 20, initial_lane_id: 0}
  ego: {speed: 22.0, target_speed: 22.0, lane_change: false}
  classes:
    truck: {fraction: 0.15}
  placed:             # relative to the ego: lane +k is k lanes to its right, dx [m] ahead
    - {kind: truck, lane: 1, dx: 8.0, speed: 22.0, target_speed: 22.0}
    - {kind: car, lane: 2, dx: -12.0, speed: 25.0, target_speed: 25.0}
  clear_radius: 200.0 # [m] random traffic this close to the ego is removed at the start
occluders: []
sensor: {range_max: 80.0}
noise: {profile: casa}
tracker: {name: robmot, preset: casa}
