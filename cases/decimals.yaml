name: arm with bare decimals in its rows (UR-like)
# Standard DH as a UR5 datasheet gives it: d1, d4, d5, d6 as bare decimals (structural
# constants, written as given), the two long links named.
convention: dh
gravity: [0, 0, -9.81]
lengths: {A2: 0.425, A3: 0.39225}
bodies:
  - {name: "1", parent: base, joint: revolute, theta: q, d: 0.089159, a: 0, alpha: pi/2}
  - {name: "2", parent: "1", joint: revolute, theta: q, d: 0, a: -A2, alpha: 0}
  - {name: "3", parent: "2", joint: revolute, theta: q, d: 0, a: -A3, alpha: 0}
  - {name: "4", parent: "3", joint: revolute, theta: q, d: 0.10915, a: 0, alpha: pi/2}
  - {name: "5", parent: "4", joint: revolute, theta: q, d: 0.09465, a: 0, alpha: -pi/2}
  - {name: "6", parent: "5", joint: revolute, theta: q, d: 0.0823, a: 0, alpha: 0}
