name: torso with two arms, written as origin rows
# A tree (a torso joint carrying two 3-joint arms) as a URDF writes it: origins with
# lengths in combinations and a named shoulder angle (sh, mirrored as -sh).
gravity: [0, 0, -9.81]
lengths: {H: 0.45, W: 0.2, LS: 0.05, LU: 0.3, LF: 0.25}
angles: {sh: 0.35}
bodies:
  - {name: torso, parent: base, joint: revolute, origin: {xyz: [0, 0, 0]}}
  - {name: lyaw, parent: torso, joint: revolute, origin: {xyz: [0, W, H], rpy: [sh, 0, 0]}}
  - {name: lpitch, parent: lyaw, joint: revolute, origin: {xyz: [LS, 0, 0], rpy: [-pi/2, 0, 0]}}
  - {name: lelbow, parent: lpitch, joint: revolute, origin: {xyz: [LU, 0, LS + LF]}}
  - {name: ryaw, parent: torso, joint: revolute, origin: {xyz: [0, -W, H], rpy: [-sh, 0, 0]}}
  - {name: rpitch, parent: ryaw, joint: revolute, origin: {xyz: [LS, 0, 0], rpy: [-pi/2, 0, 0]}}
  - {name: relbow, parent: rpitch, joint: revolute, origin: {xyz: [LU, 0, LS + LF]}}
