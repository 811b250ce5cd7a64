# @package _global_
# Redundancy study (docs/redundancy.md): the 3-link arm (unit links, joint limits) on the report's
# ellipse from 256 starts (samples of the self-motion at the first point inside the limits, no
# initial error), two cycles of 10 s, dt = 0.01 s.
# Open loop qdot = J+ xdot_d (K = 0): drifts.
#   manip-run experiment=redundancy/pseudoinverse_open_loop      (all of them: manip-run -m sweep=redundancy)
defaults:
  - override /task: tracking
  - override /arm: rrr
  - override /trajectory: ellipse
  - override /controller: pseudoinverse

arm:
  # The elbow joints fold further one way than the other; the first turns freely.
  limits: [null, [-2.6, 1.2], [-2.6, 1.2]]

sim:
  dt: 0.01
  duration: 20.0
  rollouts: 256
  initial_error: 0.0

controller:
  gain: 0.0
