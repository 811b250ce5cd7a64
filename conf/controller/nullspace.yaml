# qdot = J+ (xdot_d + K e) - (I - J+ J) k0 grad V, V = sum k_i/2 q_i^2 (redundant arms).
name: nullspace
gain: 5.0
singular_tolerance: 1.0e-3
potential_gain: 1.0
weights: null
