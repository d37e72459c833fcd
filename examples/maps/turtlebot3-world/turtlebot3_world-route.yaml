format: beaconnav-path
version: 1
sample_spacing_m: 0.05
weight_radius_m: 0.3
default_weight: 1.0
clearance_m: 0.15
waypoints:
- {x: -2.0, y: 0.0, label: dock, weight: 3, radius_m: 0.5}
- {x: -0.55, y: 0.0}
- {x: -0.55, y: 1.7}
- {x: 0.55, y: 1.7}
- {x: 0.55, y: -1.7}
- {x: 1.7, y: -0.55}
- {x: 1.7, y: 0.55, label: pick, weight: 2, radius_m: 0.5}
