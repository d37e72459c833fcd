# A nurse's round on examples/ward/ward.yaml: station -> corridor -> bed 2 -> bed 3 -> station.
format: beaconnav-path
version: 1
waypoints:
  - {x: 17.0, y: 6.0, label: station}
  - {x: 10.0, y: 6.0}
  - {x: 5.0, y: 3.5, label: bed 2}
  - {x: 2.5, y: 6.0}
  - {x: 2.5, y: 10.0, label: bed 3}
  - {x: 4.5, y: 6.0}
  - {x: 17.0, y: 6.2, label: station}
