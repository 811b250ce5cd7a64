# qdot = J+ (xdot_d + K e), J+ = J^T (J J^T)^-1, any arm. gain: 0 is the open loop that drifts.
name: pseudoinverse
gain: 5.0
singular_tolerance: 1.0e-3
