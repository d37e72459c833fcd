format: beaconnav-path
version: 1
sample_spacing_m: 0.1
weight_radius_m: 0.5
default_weight: 1.0
clearance_m: 0.2
waypoints:
- {x: 8.25, y: 32.75, label: dock, weight: 3, radius_m: 0.5}
- {x: 9.85, y: 37.55}
- {x: 17.45, y: 54.95}
- {x: 19.45, y: 54.95}
- {x: 20.65, y: 54.15}
- {x: 24.05, y: 53.25}
- {x: 26.35, y: 51.75}
- {x: 32.05, y: 53.45}
- {x: 47.15, y: 46.85, label: lab, weight: 2, radius_m: 0.5}
