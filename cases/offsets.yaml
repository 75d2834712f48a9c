name: 6R arm with named joint offsets and twists
# Named angles in the joint offsets (theta: q + th1) and named twists, MDH.
convention: mdh
gravity: [0, 0, -9.81]
lengths: {L1: 0.35, L2: 0.42, L3: 0.08, L4: 0.38, L6: 0.11}
angles: {th1: 0.3, th2: -0.5, al3: 0.9}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0, theta: q, d: L1}
  - {name: "2", parent: "1", joint: revolute, alpha: -pi/2, a: 0, theta: q + th1, d: 0}
  - {name: "3", parent: "2", joint: revolute, alpha: 0, a: L2, theta: q - pi/2 + th2, d: 0}
  - {name: "4", parent: "3", joint: revolute, alpha: al3, a: L3, theta: q, d: L4}
  - {name: "5", parent: "4", joint: revolute, alpha: pi/2, a: 0, theta: q, d: 0}
  - {name: "6", parent: "5", joint: revolute, alpha: -pi/2, a: 0, theta: q, d: L6}
