# qdot = J+ (xdot_d + K e) +- (I - J+ J) k0 grad H (redundant arms): gradient projection of a
# secondary objective H: potential V = sum k_i/2 q_i^2 (minimised), manipulability
# w = sqrt(det(J J^T)) (maximised) or joint_limits (Liegeois' distance from the limits, minimised;
# needs arm.limits).
defaults:
  - /schema_controller_nullspace@_here_
  - _self_

name: nullspace
gain: 5.0
singular_tolerance: 1.0e-3
objective: potential
# k0, the null-space term's gain, whatever the objective.
potential_gain: 1.0
# k_i per joint of the potential or the joint-limit criterion; null = all ones.
weights: null
