# @package _global_
# The redundancy study as one multirun (docs/redundancy.md): every method of
# conf/experiment/redundancy/ from the same 256 starts, one job each, one sweep table.
#   manip-run -m sweep=redundancy
#   uv run python -m studies.redundancy.figures outputs/multirun/redundancy --out docs/figures
hydra:
  sweep:
    dir: outputs/multirun/redundancy/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweeper:
    params:
      experiment: >-
        redundancy/pseudoinverse,
        redundancy/pseudoinverse_open_loop,
        redundancy/dls,
        redundancy/augmented_q1,
        redundancy/augmented_q23,
        redundancy/nullspace_potential,
        redundancy/nullspace_manipulability,
        redundancy/nullspace_joint_limits,
        redundancy/task_priority,
        redundancy/task_priority_robust
