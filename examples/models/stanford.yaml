# A Stanford-type arm (R R P R R R), standard DH geometry after Paul (1981) / Corke's toolbox;
# masses and inertias are illustrative round numbers (not a published identification).
name: stanford
description: Stanford-type arm, R R P R R R, standard DH (illustrative masses)
convention: dh
gravity: [0, 0, -9.81]
links:
  - joint: revolute
    d: 0.412
    alpha: -pi/2
    primitive: {type: solid_cylinder, mass: 9.0, radius: 0.08, length: 0.4, axis: y, origin: center}
  - joint: revolute
    d: 0.154
    alpha: pi/2
    primitive: {type: box, mass: 5.0, size: [0.12, 0.12, 0.3], center: [0, 0, -0.05]}
  - joint: prismatic
    theta: -pi/2
    a: 0.0203
    primitive: {type: slender_rod, mass: 4.0, length: 0.8, axis: z, origin: end}
  - joint: revolute
    alpha: -pi/2
    mass: 1.0
    com: [0, 0.02, 0]
    inertia: [0.002, 0.001, 0.002, 0, 0, 0]
  - joint: revolute
    alpha: pi/2
    primitive: {type: sphere, mass: 0.6, radius: 0.04}
  - joint: revolute
    primitive: {type: solid_cylinder, mass: 0.5, radius: 0.03, length: 0.06, axis: z, origin: start}
