# Damped least squares: qdot = J^T (J J^T + damping^2 I)^-1 (xdot_d + K e).
name: dls
gain: 5.0
damping: 0.05
