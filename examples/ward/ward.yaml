# A small ward (20 m x 12 m) for the route-based placement example: a corridor along y = 5..7,
# four rooms off it with 1.2 m doors (the gaps in the walls), a nurses' station to the east.
format: beaconnav-floorplan
version: 1
name: ward
resolution_m: 0.1
walls:
  - [[0, 0], [20, 0], [20, 12], [0, 12], [0, 0]]
  - [[0, 5], [2, 5]]
  - [[3.2, 5], [8, 5]]
  - [[9.2, 5], [14, 5]]
  - [[0, 7], [4, 7]]
  - [[5.2, 7], [10, 7]]
  - [[11.2, 7], [14, 7]]
  - [[7, 0], [7, 5]]
  - [[7, 7], [7, 12]]
  - [[14, 0], [14, 5]]
  - [[14, 7], [14, 12]]
free:
  - [[0, 0], [20, 0], [20, 12], [0, 12]]
