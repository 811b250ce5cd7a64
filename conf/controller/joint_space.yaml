# qdot = qdot_d + K (q_d - q), q_d from the closed-form IK of the path (2-DOF arms).
name: joint_space
gain: 5.0
elbow: up
