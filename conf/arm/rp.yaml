# Revolute joint, then a prismatic extension d in [0.5, 1.5]: end effector at d (cos q1, sin q1).
name: rp
joints: RP
lengths: [0.0, 0.0]
limits: [null, [0.5, 1.5]]
angle_convention: relative
