name: 7R arm with several named twists
# A 7-joint arm whose twists are named angles at generic values (not multiples of pi/2),
# MDH; the case of issue 8 that spent 100 s in sum families.
convention: mdh
gravity: [0, 0, -9.81]
lengths: {R1: 0.34, A2: 0.05, R3: 0.4, A4: 0.03, R5: 0.39, R7: 0.126}
angles: {al2: -1.3, al3: 1.2, al4: 0.9, al6: -1.1}
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0, a: 0, theta: q, d: R1}
  - {name: "2", parent: "1", joint: revolute, alpha: al2, a: A2, theta: q, d: 0}
  - {name: "3", parent: "2", joint: revolute, alpha: al3, a: 0, theta: q, d: R3}
  - {name: "4", parent: "3", joint: revolute, alpha: al4, a: A4, theta: q, d: 0}
  - {name: "5", parent: "4", joint: revolute, alpha: -pi/2, a: 0, theta: q, d: R5}
  - {name: "6", parent: "5", joint: revolute, alpha: al6, a: 0, theta: q, d: 0}
  - {name: "7", parent: "6", joint: revolute, alpha: pi/2, a: 0, theta: q, d: R7}
