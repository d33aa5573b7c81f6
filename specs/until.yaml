# Until with recurrence: A must not deliver before it has fetched, then deliver and recharge
# forever; B must not open before unlocking, then open and close forever.
version: 1
name: until
workspace: {bounds: [[0, 0], [4, 4]]}
regions:
  U1: {center: [0.90, 0.90], radius: 0.15}
  U2: {center: [3.00, 2.90], radius: 0.15}
  U3: {center: [1.00, 3.00], radius: 0.15}
  U4: {center: [3.10, 0.90], radius: 0.15}
  U5: {center: [2.00, 2.00], radius: 0.15}
  U6: {center: [2.10, 3.30], radius: 0.15}
agents:
  A:
    start: [2.30, 1.30, 2.40]
    leader: true
    services: {U1: [fetch], U2: [deliver], U3: [charge]}
    goal: "(!deliver U fetch) & GF deliver & GF charge"
  B:
    start: [3.015272, 0.644801, 2.40]     # 0.97 m behind A, facing it
    services: {U4: [unlock], U5: [open], U6: [close]}
    goal: "(!open U unlock) & GF open & GF close"
