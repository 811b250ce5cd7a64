# @package _global_
# The whole reference report (and the "beyond the report" batches) as one multirun: one job per
# preset conf/experiment/report_*.yaml, in the order of the report, and one sweep table.
#   manip-run -m sweep=report
# Figures and the numbers of docs/reproduction.md from its tables:
#   uv run --extra figures python -m runner.figures outputs/multirun --out docs/figures
# The sweep goes to outputs/multirun/report/<date>/<time> (hydra.sweep.dir=... to choose).
hydra:
  sweep:
    dir: outputs/multirun/report/${now:%Y-%m-%d}/${now:%H-%M-%S}
  sweeper:
    params:
      experiment: >-
        report_p1_rp_ellipses,
        report_p1_rp_isotropy,
        report_p1_rp_yoshikawa,
        report_p1_rr_ellipses,
        report_p1_rr_ellipses_relative,
        report_p1_rr_isotropy,
        report_p1_rr_isotropy_relative,
        report_p1_rr_yoshikawa,
        report_p1_rr_yoshikawa_relative,
        report_p2_circle_joint_space,
        report_p2_circle_task_space,
        report_p2_ellipse_joint_space,
        report_p2_ellipse_task_space,
        report_p3_circle_augmented_q1,
        report_p3_circle_augmented_q1_relative,
        report_p3_circle_augmented_q23,
        report_p3_circle_augmented_q23_relative,
        report_p3_circle_nullspace,
        report_p3_circle_nullspace_relative,
        report_p3_circle_pseudoinverse,
        report_p3_circle_pseudoinverse_relative,
        report_p3_ellipse_augmented_q1,
        report_p3_ellipse_augmented_q1_relative,
        report_p3_ellipse_augmented_q23,
        report_p3_ellipse_augmented_q23_relative,
        report_p3_ellipse_nullspace,
        report_p3_ellipse_nullspace_relative,
        report_p3_ellipse_pseudoinverse,
        report_p3_ellipse_pseudoinverse_relative,
        report_beyond_augmented_q1,
        report_beyond_augmented_q23,
        report_beyond_augmented_q23_relative,
        report_beyond_dls,
        report_beyond_nullspace,
        report_beyond_pseudoinverse,
        report_beyond_pseudoinverse_closed_loop
