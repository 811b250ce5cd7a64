# The report's RR arm: links 3 and 2 (a1 a2 = 6, a2 / a1 = 2/3), revolute joints a full turn.
name: rr
joints: RR
lengths: [3.0, 2.0]
limits: null
angle_convention: relative
