"""Compiled tracking: every controller's step, its flags and its statistics in one fused loop.

A tracking step of the NumPy reference (:mod:`manip.simulation`, :mod:`manip.controllers`) is
a few dozen NumPy calls over the batch of rollouts, so its cost is call overhead, not
arithmetic. Here the same step is written once per configuration and compiled with numba
(LLVM): one loop over the steps of each rollout, the rollouts spread over the machine's cores,
nothing allocated per step, the summary statistics accumulated as the samples are made.

The NumPy library stays the reference: the kernels repeat its arithmetic operation for
operation (``tests/manip/test_compiled.py`` compares every controller, objective, secondary
task and integrator per step), and a controller class the kernels do not know (a subclass a
user registers) is never compiled (:func:`supports`).

- :mod:`manip.compiled.plan` — which kernel fits, the controller as arrays (no numba);
- :mod:`manip.compiled.layout` — the columns of the loop's statistics and records (no numba);
- :mod:`manip.compiled.cache` — the cache folder, the lazy import of numba;
- :mod:`manip.compiled.chain`, :mod:`manip.compiled.linalg3`, :mod:`manip.compiled.pose`,
  :mod:`manip.compiled.laws` — kinematics, 3 x 3 algebra, the 3-row pose task
  (``task_space=pose``) and the command laws of one configuration;
- :mod:`manip.compiled.engine` — the parallel loop over rollouts and steps;
- :mod:`manip.compiled.run` — :func:`run` (statistics, chosen series) and :func:`simulate`;
- :mod:`manip.compiled.selfmotion` — the self-motion search's ascent
  (:func:`manip.selfmotion.best_over_self_motion`, ``engine="compiled"``), and
  :mod:`manip.compiled.selfmotion_plan` — whether it fits, and the call into it (no numba).

Importing this package does not import numba; the first :func:`run` does.
"""

from manip.compiled.plan import supports
from manip.compiled.run import CompiledRun, NoKernelError, run, simulate

__all__ = ["CompiledRun", "NoKernelError", "run", "simulate", "supports"]
