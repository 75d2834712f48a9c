name: URDF-like arm (origin rows, lengths in combinations, named rpy)
# A 6R arm written as a URDF would be: each joint frame by an origin (xyz, rpy) in its
# parent's frame, lengths entering in combinations (L1 + L2) and named mounting angles
# (tilt, roll6) beside the usual quarter turns.
gravity: [0, 0, -9.81]
lengths: {L1: 0.12, L2: 0.08, L3: 0.35, L4: 0.05, L5: 0.3, L6: 0.09}
angles: {tilt: 0.25, roll6: -0.6}
bodies:
  - {name: "1", parent: base, joint: revolute, origin: {xyz: [0, 0, L1 + L2]}}
  - {name: "2", parent: "1", joint: revolute, origin: {xyz: [L4, 0, 0], rpy: [pi/2, tilt, 0]}}
  - {name: "3", parent: "2", joint: revolute, origin: {xyz: [L3, 0, 0]}}
  - {name: "4", parent: "3", joint: revolute, origin: {xyz: [L5 - L4, 0, L6], rpy: [-pi/2, 0, 0]}}
  - {name: "5", parent: "4", joint: revolute, origin: {xyz: [0, 0, 0], rpy: [pi/2, 0, 0]}}
  - {name: "6", parent: "5", joint: revolute, origin: {xyz: [0, 0, 2*L6], rpy: [roll6 - pi/2, 0, 0]}}
