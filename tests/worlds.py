"""Small worlds that tests in more than one folder stand in: the texts of their floor plans.

A test writes the text it needs into its own ``tmp_path``; what it puts in the world (route,
beacons) stays beside the test, where the reader needs it.
"""

from __future__ import annotations

#: 8 m x 4 m, 5 cm cells, and a wall stub from the top wall at x = 4 down to y = 2.5 (it hides
#: what is left of it from what is right of it, above y = 2.5).
STUB_ROOM_MAP = """\
format: beaconnav-floorplan
version: 1
resolution_m: 0.05
walls:
  - [[0, 0], [8, 0], [8, 4], [0, 4], [0, 0]]
  - [[4, 4], [4, 2.5]]
free:
  - [[0, 0], [8, 0], [8, 4], [0, 4]]
"""

#: 8 m x 5 m, 10 cm cells, no inner walls.
OPEN_ROOM_MAP = """\
format: beaconnav-floorplan
version: 1
resolution_m: 0.1
walls:
  - [[0, 0], [8, 0], [8, 5], [0, 5], [0, 0]]
free:
  - [[0, 0], [8, 0], [8, 5], [0, 5]]
"""
