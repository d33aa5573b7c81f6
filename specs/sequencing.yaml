# Sequencing with recurrence: pick something up and later drop it off (once), and come back to a
# home/dock region and to the pick-up/inspection region infinitely often.
version: 1
name: sequencing
workspace: {bounds: [[0, 0], [4, 4]]}
regions:
  Q1: {center: [0.80, 2.60], radius: 0.15}
  Q2: {center: [3.20, 3.20], radius: 0.15}
  Q3: {center: [1.50, 1.00], radius: 0.15}
  Q4: {center: [3.00, 1.20], radius: 0.15}
  Q5: {center: [2.20, 2.20], radius: 0.15}
  Q6: {center: [1.70, 3.30], radius: 0.15}
agents:
  A:
    start: [2.20, 1.40, 0.30]
    leader: true
    services: {Q1: [pick], Q2: [drop], Q3: [home]}
    goal: "F(pick & F drop) & GF home & GF pick"
  B:
    start: [1.273324, 1.113345, 0.30]     # 0.97 m behind A, facing it
    services: {Q4: [inspect], Q6: [report], Q5: [dock]}
    goal: "F(inspect & F report) & GF dock & GF inspect"
