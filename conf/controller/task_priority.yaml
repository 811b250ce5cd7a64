# Task priority: the end effector first, a secondary task x2 in its null space,
#   qdot = J+ v + (J2 N)+ (v2 - J2 J+ v)       (Nakamura, Hanafusa & Yoshikawa 1987)
#   qdot = J+ v + N J2+ v2        robust: true   (Chiaverini 1997, singularity-robust)
# with v = xdot_d + K e, v2 = K2 (x2_d - x2), N = I - J+ J. Needs 2 + dim(x2) joints.
defaults:
  - /schema_controller_task_priority@_here_
  - _self_

name: task_priority
gain: 5.0
singular_tolerance: 1.0e-3
# link_angle: the absolute angle of link secondary_link; link_tip: the position of its end.
secondary: link_angle
secondary_link: 3
# [angle] in rad for link_angle, [x, y] for link_tip.
secondary_target: [0.0]
secondary_gain: 5.0
robust: false
