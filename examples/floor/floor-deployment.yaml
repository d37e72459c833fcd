# beaconnav deployment: where each beacon is mounted (metres, map frame).
format: beaconnav-deployment
version: 1
map: {file: floor.yaml}
path: {file: floor-route.yaml}
model:
  coverage: triangle
  half_angle_deg: 27.5
  max_range_m: 3.0
  utility: {'0': 0.0, '1': 1.0, '2': 2.0, well_heard: 3.0, well_seen: 5.0}
  sample_spacing_m: 0.1
  orientations: 16
beacons:
- {id: 1, x: 34.0, y: 3.1, theta_deg: 90.0}
- {id: 2, x: 34.0, y: 5.5, theta_deg: 180.0}
- {id: 3, x: 30.2, y: 6.0, theta_deg: 0.0}
- {id: 4, x: 30.0, y: 7.0, theta_deg: 315.0}
- {id: 5, x: 30.0, y: 11.0, theta_deg: 135.0}
- {id: 6, x: 13.5, y: 13.4, theta_deg: 45.0}
- {id: 7, x: 28.0, y: 13.6, theta_deg: 22.5}
- {id: 8, x: 30.0, y: 13.6, theta_deg: 135.0}
- {id: 9, x: 13.5, y: 15.6, theta_deg: 315.0}
- {id: 10, x: 17.5, y: 15.6, theta_deg: 225.0}
- {id: 11, x: 30.0, y: 15.6, theta_deg: 225.0}
- {id: 12, x: 42.0, y: 15.6, theta_deg: 337.5}
- {id: 13, x: 52.0, y: 15.6, theta_deg: 202.5}
- {id: 14, x: 53.0, y: 15.6, theta_deg: 180.0}
- {id: 15, x: 52.0, y: 15.8, theta_deg: 67.5}
- {id: 16, x: 53.0, y: 15.8, theta_deg: 202.5}
score:
  utility: 69.89999999999716
  class_fractions: {'0': 0.7861091471585996, '1': 0.10938989331031544, '2': 0.05438938829395674,
    well_heard: 0.020777968561735957, well_seen: 0.029333602675392294}
  algorithm: exact
  seed: 1
  upper_bound: 69.89999999999716
  gap: 0.0
  runtime_s: 6.529629575999934
