"""Small missions with obstacles shared by the tests."""

#: The pair both missions carry: A leads and serves P1 and P2, G serves P3.
_PAIR = """\
agents:
  A:
    start: [1.6, 1.8, 0.0]
    leader: true
    services: {P1: [a1], P2: [a2]}
    goal: "GF a1 & GF a2"
  G:
    start: [0.63, 1.8, 0.0]
    services: {P3: [g3]}
    goal: "GF g3"
"""

#: A 6 × 4 m arena cut by a wall from the floor up to y = 2.2 (a detour over it), a turned table, a pillar.
WALL = """\
version: 1
name: wall
workspace: {bounds: [[0, 0], [6, 4]]}
regions:
  P1: {center: [1.5, 1.0], radius: 0.15}
  P2: {center: [4.5, 1.0], radius: 0.15}
  P3: {center: [4.5, 3.0], radius: 0.15}
obstacles:
  wall:   {polygon: [[2.9, 0.0], [3.1, 0.0], [3.1, 2.2], [2.9, 2.2]]}
  table:  {box: {center: [1.0, 3.0], size: [0.8, 0.6], angle: 0.3}}
  pillar: {circle: {center: [5.3, 2.0], radius: 0.2}}
""" + _PAIR

#: The wall for a run: A serves P1 and P2 on either side of it (the leg between them goes over its
#: top), G serves P3 up in the free corner.
WALL_RUN = """\
version: 1
name: wall-run
workspace: {bounds: [[0, 0], [6, 4.5]]}
regions:
  P1: {center: [1.5, 1.0], radius: 0.15}
  P2: {center: [4.5, 1.0], radius: 0.15}
  P3: {center: [1.2, 3.6], radius: 0.15}
obstacles:
  wall: {polygon: [[2.9, 0.0], [3.1, 0.0], [3.1, 2.2], [2.9, 2.2]]}
""" + _PAIR
