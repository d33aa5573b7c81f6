# The paper's experiment: two robots carry one object in a 4 x 4 m arena (layout of sim-notes §5).
version: 1
name: paper-experiment
workspace: {bounds: [[0, 0], [4.6, 4]]}
regions:
  P1: {center: [1.30, 3.47], radius: 0.15}
  P2: {center: [3.48, 1.78], radius: 0.15}
  P3: {center: [2.91, 0.52], radius: 0.15}
  P4: {center: [2.32, 2.53], radius: 0.15}
  P5: {center: [1.06, 0.62], radius: 0.15}
object: {length: 1.0, stiffness: 250, max_force: 30, torsion: 2.0}
agents:
  A:
    start: [1.53, 3.63, 0.50]
    leader: true
    services: {P1: [pA1], P4: [pA4], P5: [pA5]}
    goal: "GF(pA1 & X(pA4 & X pA5))"
  G:
    start: [0.678745, 3.164957, 0.50]     # 0.97 m behind A, facing it
    services: {P2: [pG2], P3: [pG3]}
    goal: "GF pG2 & GF pG3"
protocol: {f_syn: 1.0, t_syn: 3.0, w1: 2.0, w2: 2.4}
planner: {suffix_weight: 10}
simulation: {dt: 0.001, sample_rate: 100, duration: 900, cycles: 2, seed: 0,
             noise: {force: 0.1, torque: 0.01, lateral: 0.1}}
controllers: {}
