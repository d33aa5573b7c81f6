# An office around a U-shaped core (a non-convex obstacle): one place lies inside the U's pocket,
# the others in the corners, so the straight lines between them cross the core; a desk and a pillar.
version: 1
name: office
workspace: {bounds: [[0, 0], [8, 7]]}
regions:
  O1: {center: [1.2, 1.2], radius: 0.15}
  O2: {center: [6.8, 1.2], radius: 0.15}
  O3: {center: [6.8, 6.0], radius: 0.15}
  NOOK: {center: [4.0, 4.4], radius: 0.15}  # inside the core's pocket
obstacles:
  core: {polygon: [[2.3, 2.5], [5.7, 2.5], [5.7, 5.0], [5.0, 5.0], [5.0, 3.2], [3.0, 3.2], [3.0, 5.0], [2.3, 5.0]]}
  desk: {box: {center: [1.0, 4.2], size: [0.8, 1.2], angle: 0.0}}
  pillar: {circle: {center: [6.6, 3.6], radius: 0.25}}
object: {length: 1.0, stiffness: 250, max_force: 30, torsion: 2.0}
agents:
  A:
    start: [1.8, 1.3, 0.0]
    leader: true
    services: {O1: [a1], NOOK: [a_nook]}
    goal: "GF a1 & GF a_nook"
  G:
    start: [0.83, 1.3, 0.0]                 # 0.97 m behind A, facing it
    services: {O2: [g2], O3: [g3]}
    goal: "GF g2 & GF g3"
protocol: {f_syn: 1.0, t_syn: 3.0, w1: 2.0, w2: 2.4}
simulation: {duration: 1800}
