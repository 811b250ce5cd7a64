# @package _global_
# A path followed by a controller from sim.rollouts starts. objective: the summary column the
# job reports, aggregated over the rollouts (runner/objective.py: error_final is the median).
task:
  name: tracking
objective: error_final
