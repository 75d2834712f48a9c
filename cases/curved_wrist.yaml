name: curved-wrist arm (standard DH, Kinova-Jaco-like)
# A 6R arm with a curved wrist as manufacturers publish it: the wrist twists are
# 2*aa and the wrist offsets are combinations of the link lengths with sin(aa)/sin(2*aa).
# Values are those of the Kinova Jaco 2 (aa = 11*pi/72); the base parameters and their
# expressions do not depend on them.
convention: dh
gravity: [0, 0, -9.81]
lengths:
  D1: 0.2755
  D2: 0.41
  D3: 0.2073
  D4: 0.0741
  D5: 0.0741
  D6: 0.16
  e2: 0.0098
angles:
  aa: 0.47996554429844
bodies:
  - {name: "1", parent: base, joint: revolute, theta: q, d: D1, a: 0, alpha: pi/2}
  - {name: "2", parent: "1", joint: revolute, theta: q, d: 0, a: D2, alpha: pi}
  - {name: "3", parent: "2", joint: revolute, theta: q, d: -e2, a: 0, alpha: pi/2}
  - {name: "4", parent: "3", joint: revolute, theta: q, d: -(D3 + sin(aa)/sin(2*aa)*D4), a: 0, alpha: 2*aa}
  - {name: "5", parent: "4", joint: revolute, theta: q, d: -(sin(aa)/sin(2*aa)*D4 + sin(aa)/sin(2*aa)*D5), a: 0, alpha: 2*aa}
  - {name: "6", parent: "5", joint: revolute, theta: q, d: -(sin(aa)/sin(2*aa)*D5 + D6), a: 0, alpha: pi}
