# Universal Robots UR5, Khalil's MDH notation, written by hand from the published DH
# table (d1 = 0.089159, a2 = 0.425, a3 = 0.39225, d4 = 0.10915, d5 = 0.09465 m; the
# flange d6 = 0.0823 m only places the massless tool frame and is left out). The signs
# and the zero pose are those of cases/urdf/ur5_robot.urdf (ros-industrial's
# ur_description): at q = 0 the arm lies along +x0, joints 2-4 turn about +y0, joint 5
# about -z0; so q here is the URDF's q and tests/test_robots.py compares the two files.
# Base parameters with gravity along -z0: 36 (vertical axis 1, parallel axes 2, 3, 4).
name: UR5 (MDH)
convention: mdh
gravity: [0, 0, -9.81]
lengths:
  D1: 0.089159
  A3: 0.425
  A4: 0.39225
  D4: 0.10915
  D5: 0.09465
bodies:
  - {name: "1", parent: base, joint: revolute, alpha: 0,     a: 0,  theta: q, d: D1}
  - {name: "2", parent: "1",  joint: revolute, alpha: -pi/2, a: 0,  theta: q, d: 0}
  - {name: "3", parent: "2",  joint: revolute, alpha: 0,     a: A3, theta: q, d: 0}
  - {name: "4", parent: "3",  joint: revolute, alpha: 0,     a: A4, theta: q, d: D4}
  - {name: "5", parent: "4",  joint: revolute, alpha: -pi/2, a: 0,  theta: q, d: D5}
  - {name: "6", parent: "5",  joint: revolute, alpha: pi/2,  a: 0,  theta: q, d: 0}
