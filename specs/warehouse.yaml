# A warehouse of two halls joined by one doorway: shelves along the walls, and each robot serves a
# place in either hall, so every leg between them passes the doorway (1.8 m wide: the pair's route
# keeps 0.64 m from every obstacle, the footprint plus the rod's off-tracking in a turn).
version: 1
name: warehouse
workspace: {bounds: [[0, 0], [10, 6]]}
regions:
  P1: {center: [1.2, 3.0], radius: 0.15}    # west hall, by the west wall
  P2: {center: [8.8, 3.0], radius: 0.15}    # east hall, by the east wall
  P3: {center: [2.5, 1.9], radius: 0.15}    # in front of the west hall's south shelf
  P4: {center: [7.5, 4.1], radius: 0.15}    # in front of the east hall's north shelf
obstacles:
  wall_south: {polygon: [[4.9, 0.0], [5.1, 0.0], [5.1, 2.1], [4.9, 2.1]]}
  wall_north: {polygon: [[4.9, 3.9], [5.1, 3.9], [5.1, 6.0], [4.9, 6.0]]}
  shelf_sw: {box: {center: [2.5, 0.75], size: [3.0, 0.5]}}
  shelf_nw: {box: {center: [2.5, 5.25], size: [3.0, 0.5]}}
  shelf_se: {box: {center: [7.5, 0.75], size: [3.0, 0.5]}}
  shelf_ne: {box: {center: [7.5, 5.25], size: [3.0, 0.5]}}
object: {length: 1.0, stiffness: 250, max_force: 30, torsion: 2.0}
agents:
  A:
    start: [2.2, 3.0, 0.0]
    leader: true
    services: {P1: [pick1], P2: [drop2]}
    goal: "GF pick1 & GF drop2"
  G:
    start: [1.23, 3.0, 0.0]                 # 0.97 m behind A, facing it
    services: {P3: [pick3], P4: [drop4]}
    goal: "GF pick3 & GF drop4"
protocol: {f_syn: 1.0, t_syn: 3.0, w1: 2.0, w2: 2.4}
simulation: {duration: 1800}
