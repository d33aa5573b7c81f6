# Surveillance with a safety constraint: each robot patrols two posts forever and must never
# provide its forbidden service (raising a false alarm, dumping cargo) although it could.
version: 1
name: surveillance
workspace: {bounds: [[0, 0], [4, 4]]}
regions:
  S1: {center: [0.90, 0.90], radius: 0.15}
  S2: {center: [3.10, 0.90], radius: 0.15}
  S3: {center: [3.10, 3.10], radius: 0.15}
  S4: {center: [0.90, 3.10], radius: 0.15}
  S5: {center: [2.00, 2.00], radius: 0.15}
  S6: {center: [2.00, 0.80], radius: 0.15}
agents:
  A:
    start: [2.00, 1.40, 0.00]
    leader: true
    services: {S1: [watch1], S3: [watch3], S5: [alarm]}
    goal: "GF watch1 & GF watch3 & G !alarm"
  B:
    start: [1.03, 1.40, 0.00]             # 0.97 m behind A, facing it
    services: {S2: [scan2], S4: [scan4], S6: [dump]}
    goal: "GF scan2 & GF scan4 & G !dump"
