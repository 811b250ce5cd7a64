# @package _global_
# The whole reference report (and the "beyond the report" batches) as one multirun: one job per
# preset conf/experiment/report/*.yaml, in the order of the report, and one sweep table.
#   manip-run -m sweep=report
# Figures and the numbers of docs/reproduction.md from its tables:
#   uv run python -m studies.report.figures outputs/multirun --out docs/figures
# The sweep goes to outputs/multirun/report/<date>/<time> (hydra.sweep.dir=... to choose).
defaults:
  - override /hydra/sweeper: manip

hydra:
  sweep:
    dir: outputs/multirun/report/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweeper:
    params:
      experiment: >-
        report/p1_rp_ellipses,
        report/p1_rp_isotropy,
        report/p1_rp_yoshikawa,
        report/p1_rr_ellipses,
        report/p1_rr_ellipses_relative,
        report/p1_rr_isotropy,
        report/p1_rr_isotropy_relative,
        report/p1_rr_yoshikawa,
        report/p1_rr_yoshikawa_relative,
        report/p2_circle_joint_space,
        report/p2_circle_task_space,
        report/p2_ellipse_joint_space,
        report/p2_ellipse_task_space,
        report/p3_circle_augmented_q1,
        report/p3_circle_augmented_q1_relative,
        report/p3_circle_augmented_q23,
        report/p3_circle_augmented_q23_relative,
        report/p3_circle_nullspace,
        report/p3_circle_nullspace_relative,
        report/p3_circle_pseudoinverse,
        report/p3_circle_pseudoinverse_relative,
        report/p3_ellipse_augmented_q1,
        report/p3_ellipse_augmented_q1_relative,
        report/p3_ellipse_augmented_q23,
        report/p3_ellipse_augmented_q23_relative,
        report/p3_ellipse_nullspace,
        report/p3_ellipse_nullspace_relative,
        report/p3_ellipse_pseudoinverse,
        report/p3_ellipse_pseudoinverse_relative,
        report/beyond_augmented_q1,
        report/beyond_augmented_q23,
        report/beyond_augmented_q23_relative,
        report/beyond_dls,
        report/beyond_nullspace,
        report/beyond_pseudoinverse,
        report/beyond_pseudoinverse_closed_loop
