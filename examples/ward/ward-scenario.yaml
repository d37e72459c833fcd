# Route scenario for examples/ward/ward.yaml: the beds, the station and the door are where trips
# start and end; tables are static obstacles, chairs move about in the day room (sampled per trip).
format: beaconnav-scenario
version: 1
map: ward.yaml
grid_m: 0.5
points_of_interest:
  - {x: 2.0, y: 2.0, label: bed 1}
  - {x: 5.0, y: 3.5, label: bed 2}
  - {x: 2.5, y: 10.0, label: bed 3}
  - {x: 9.5, y: 2.0, label: bed 4}
  - {x: 12.0, y: 10.5, label: bed 5}
  - {x: 17.0, y: 6.0, label: station}
  - {x: 19.5, y: 1.0, label: store}
  - {x: 10.0, y: 6.0, label: corridor}
obstacles:
  - {polygon: [[16, 9], [18.5, 9], [18.5, 10], [16, 10]], material: furniture}
  - {polygon: [[3, 1], [4.5, 1], [4.5, 2], [3, 2]], material: furniture}
  - {polygon: [[15.5, 2.5], [16, 2.5], [16, 4.5], [15.5, 4.5]], material: glass}
dynamic_areas:
  - {polygon: [[8, 8], [13.5, 8], [13.5, 11.5], [8, 11.5]], size_m: [1.6, 0.8], count: 2}
  - {polygon: [[15, 5.2], [19.8, 5.2], [19.8, 6.8], [15, 6.8]], size_m: [1.0, 0.6], count: 1}
materials: {furniture: 0.3, glass: 0.7}
trips: 150
reuse: 0.5
seed: 1
sensors:
  range_m: 6.0
  beta_per_m: 0.15
  cost: 1.0
  cost_areas:
    - {polygon: [[14, 0], [20, 0], [20, 5], [14, 5]], cost: 2.0}
  spacing_m: 1.0
