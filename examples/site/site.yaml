# beaconnav site: two floors of one building; 20 beacons split across them by
# `beaconnav place --site` to maximise the sum of the floors' utilities.
format: beaconnav-site
version: 1
name: example building
beacons: 20
floors:
  - {name: office, map: ../office/office.yaml, path: ../office/office-route.yaml}
  - {name: floor, map: ../floor/floor.yaml, path: ../floor/floor-route.yaml}
