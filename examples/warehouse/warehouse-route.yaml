# beaconnav path: waypoints visited in order (metres, map frame).
format: beaconnav-path
version: 1
sample_spacing_m: 0.25
weight_radius_m: 0.5
default_weight: 1.0
clearance_m: 0.4
waypoints:
- {x: 6.5125, y: 5.0, weight: 2.0, radius_m: 2.0, label: dock 1}
- {x: 18.369331, y: 11.0, label: aisle 1}
- {x: 18.369331, y: 57.2}
- {x: 22.753918, y: 57.2, label: aisle 2}
- {x: 22.753918, y: 11.0}
- {x: 27.022792, y: 11.0, label: aisle 3}
- {x: 27.022792, y: 57.2}
- {x: 31.270486, y: 57.2, label: aisle 4}
- {x: 31.270486, y: 11.0}
- {x: 35.575318, y: 11.0, label: aisle 5}
- {x: 35.575318, y: 57.2}
- {x: 39.996748, y: 57.2, label: aisle 6}
- {x: 39.996748, y: 11.0}
- {x: 44.332361, y: 11.0, label: aisle 7}
- {x: 44.332361, y: 57.2}
- {x: 48.693254, y: 57.2, label: aisle 8}
- {x: 48.693254, y: 11.0}
- {x: 53.357057, y: 11.0, label: aisle 9}
- {x: 53.357057, y: 57.2}
- {x: 57.761437, y: 57.2, label: aisle 10}
- {x: 57.761437, y: 11.0}
- {x: 62.026731, y: 11.0, label: aisle 11}
- {x: 62.026731, y: 57.2}
- {x: 66.328246, y: 57.2, label: aisle 12}
- {x: 66.328246, y: 11.0}
- {x: 70.501207, y: 11.0, label: aisle 13}
- {x: 70.501207, y: 57.2}
- {x: 74.571213, y: 57.2, label: aisle 14}
- {x: 74.571213, y: 11.0}
- {x: 78.845151, y: 11.0, label: aisle 15}
- {x: 78.845151, y: 57.2}
- {x: 83.134381, y: 57.2, label: aisle 16}
- {x: 83.134381, y: 11.0}
- {x: 87.230897, y: 11.0, label: aisle 17}
- {x: 87.230897, y: 57.2}
- {x: 91.454495, y: 57.2, label: aisle 18}
- {x: 91.454495, y: 11.0}
- {x: 6.5125, y: 5.0, weight: 2.0, radius_m: 2.0, label: dock 1}
- {x: 78.845151, y: 57.2, label: 'pick, aisle 15'}
- {x: 6.5125, y: 5.0, weight: 2.0, radius_m: 2.0, label: dock 1}
- {x: 31.3625, y: 5.0, weight: 2.0, radius_m: 2.0, label: dock 3}
- {x: 44.332361, y: 57.2, label: 'pick, aisle 7'}
- {x: 31.3625, y: 5.0, weight: 2.0, radius_m: 2.0, label: dock 3}
- {x: 93.4875, y: 5.0, weight: 2.0, radius_m: 2.0, label: dock 8}
- {x: 57.761437, y: 57.2, label: 'pick, aisle 10'}
- {x: 93.4875, y: 5.0, weight: 2.0, radius_m: 2.0, label: dock 8}
- {x: 81.0625, y: 5.0, weight: 2.0, radius_m: 2.0, label: dock 7}
- {x: 31.270486, y: 57.2, label: 'pick, aisle 4'}
- {x: 81.0625, y: 5.0, weight: 2.0, radius_m: 2.0, label: dock 7}
- {x: 81.0625, y: 5.0, weight: 2.0, radius_m: 2.0, label: dock 7}
- {x: 91.454495, y: 57.2, label: 'pick, aisle 18'}
- {x: 81.0625, y: 5.0, weight: 2.0, radius_m: 2.0, label: dock 7}
