# beaconnav path: waypoints visited in order (metres, map frame).
format: beaconnav-path
version: 1
sample_spacing_m: 0.1
weight_radius_m: 0.5
default_weight: 1.0
clearance_m: 0.3
waypoints:
- {x: 14.0, y: 6.0, weight: 3.0, radius_m: 1.5, label: lab docking station}
- {x: 14.0, y: 14.6, label: main corridor}
- {x: 27.0, y: 18.0, label: 'open plan, west'}
- {x: 45.0, y: 28.0}
- {x: 45.0, y: 17.5, label: 'open plan, east'}
- {x: 54.0, y: 19.5, label: meeting room}
- {x: 29.0, y: 14.6}
- {x: 29.0, y: 7.0, label: cross corridor}
- {x: 45.0, y: 4.0, weight: 2.0, radius_m: 2.0, label: store aisle}
- {x: 45.0, y: 10.0, weight: 2.0, radius_m: 2.0}
