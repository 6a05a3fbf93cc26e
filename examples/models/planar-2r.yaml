# Planar 2R arm in the vertical x-y plane, the same as the built-in 'planar-2r'.
name: planar-2r-file
description: two slender rods in a vertical plane (model-file twin of the built-in)
convention: dh
gravity: [0, -g, 0]
parameters: {m1: 1.0, m2: 1.0, l1: 1.0, l2: 1.0, g: 9.81}
links:
  - joint: revolute
    a: l1
    mass: m1
    com: [-l1/2, 0, 0]
    inertia: [0, m1*l1**2/12, m1*l1**2/12, 0, 0, 0]
  - joint: revolute
    a: l2
    primitive: {type: slender_rod, mass: m2, length: l2, axis: x, origin: end}
