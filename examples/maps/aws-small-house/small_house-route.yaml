format: beaconnav-path
version: 1
sample_spacing_m: 0.1
weight_radius_m: 0.5
default_weight: 1.0
clearance_m: 0.25
waypoints:
- {x: -8.0, y: -4.0, label: dock, weight: 3, radius_m: 1.0}
- {x: -5.0, y: 0.0}
- {x: 1.0, y: 4.5, label: kitchen, weight: 2, radius_m: 1.0}
- {x: 7.0, y: -1.0}
- {x: 6.0, y: -3.5, label: bedroom, weight: 2, radius_m: 1.0}
