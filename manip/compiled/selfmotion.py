"""The self-motion search's ascent, compiled: :func:`manip.selfmotion._ascend` per start.

The NumPy reference steps every row (a start ``(d, s)`` on its point) at once, with fancy
indexing of the shrinking set of rows that have not converged; each row's arithmetic is its
own, so here one loop runs each row's ascent from start to end, the rows spread over the cores
(``parallel``, ``prange``; ``nogil``). Per row and step, as the reference:

1. the BFGS direction ``p = H ∇f`` (Nocedal & Wright, *Numerical Optimization*, 2006,
   eq. 6.17; the first step scaled by eq. 6.20), at most ``LARGEST_STEP`` long;
2. a trial whose distal length leaves the lengths that reach the point moved back onto them
   by Newton's method (eq. 6 of :mod:`manip.selfmotion`), a bounded distal joint clipped;
3. the metric, reachability and chart gradient of the trial (eqs. 2 – 4);
4. the step taken where the metric improves (and ``H`` updated where ``sᵀy > 0``), else
   shortened by ``SHRINK``; a row whose step fell below ``CONVERGED_STEP`` restarts from
   ``H = I`` once and has converged when that fails too.

The operations are the reference's, in the same order, its sums included (:func:`_sum` is
NumPy's pairwise summation, :func:`_matrix_row` the reference's column loop): the maps are
the reference's to the bit where NumPy's ``sin``/``cos`` are libm's, as on x86-64-v3
(``tests/manip/test_selfmotion_compiled.py`` states its tolerance).

The arm is passed as arrays: ``lengths: (n,)``, ``relative`` (the angle convention),
``restricting: (n,)``, ``lower, upper: (n,)`` its limits (relative angles),
``distal_lower, distal_upper: (n − 2,)`` and ``bounded, full_turn: (n − 2,)`` of the distal
joints (:func:`manip.compiled.selfmotion_plan.ascend` builds them).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

from manip.compiled.chain import maximum, metric_of, minimum, wrap_angle

FIRST_STEP, LARGEST_STEP, CONVERGED_STEP = 0.25, 1.0, 1e-7
SHRINK = 0.25
SHELL_MARGIN = 0.05
REACH_TOLERANCE = 1e-9
SINGULAR_FLOOR = 8.0 * np.finfo(float).eps
NEWTON_ITERATIONS = 12
#: The metrics the kernel knows, numbered as :func:`manip.compiled.chain.metric_of` does.
CONDITION, ISOTROPY, SIGMA_MIN, YOSHIKAWA = range(4)


@njit(cache=True, inline="always", error_model="numpy")
def _tails(lengths, d, tails_x, tails_y, links_x, links_y) -> None:
    """Links ``l′₂ … l′ₙ`` and tails ``t′₂ … t′ₙ`` of the distal joints ``d`` (eq. 1)."""
    count = tails_x.shape[0]
    angle = 0.0
    for i in range(count):
        if i > 0:
            angle = angle + d[i - 1]
        links_x[i] = lengths[i + 1] * math.cos(angle)
        links_y[i] = lengths[i + 1] * math.sin(angle)
    sum_x = 0.0
    sum_y = 0.0
    for i in range(count - 1, -1, -1):
        if i == count - 1:
            sum_x = links_x[i]
            sum_y = links_y[i]
        else:
            sum_x = sum_x + links_x[i]
            sum_y = sum_y + links_y[i]
        tails_x[i] = sum_x
        tails_y[i] = sum_y


@njit(cache=True, inline="always", error_model="numpy")
def _inside(value: float, lower: float, upper: float) -> bool:
    slack = 1e-9 * max(upper - lower, 1.0)
    value = wrap_angle(value)
    return value >= lower - slack and value <= upper + slack


@njit(cache=True, inline="always", error_model="numpy")
def _weights(metric: int, a: float, b: float, c: float):
    """``W = ∂f/∂T′`` of the metric's ascent objective (:mod:`manip.metrics`' ascent weights)."""
    if metric == YOSHIKAWA:
        return c, -b, a
    if metric == SIGMA_MIN:
        half = 0.5 * (a - c)
        epsilon = 1e-5 * (a + c)
        rho = math.sqrt(half * half + b * b + epsilon * epsilon)
        return 0.5 - 0.5 * half / rho, -0.5 * b / rho, 0.5 + 0.5 * half / rho
    determinant = a * c - b * b
    trace = a + c
    scale = 4.0 / (trace * trace)
    diagonal = -2.0 * determinant * scale / trace
    w_xx, w_xy, w_yy = scale * c + diagonal, -scale * b, scale * a + diagonal
    if metric == CONDITION:
        return -w_xx, -w_xy, -w_yy
    return w_xx, w_xy, w_yy


@njit(cache=True, error_model="numpy")
def chart_gradient(lengths, relative, restricting, lower, upper, metric, reduce_sign, d,
                   branch, px, py, gradient, tails_x, tails_y, links_x, links_y,
                   buffer):  # fmt: skip
    """The score (the metric, negated for ``reduce="min"``; −inf where unreachable) of the
    chart point ``(d, s)`` on ``(px, py)`` and ``∇_d f`` into ``gradient`` (eq. 4, NaN on the
    chart's edge): :func:`manip.selfmotion.chart_gradient` for one row."""
    a1 = lengths[0]
    count = tails_x.shape[0]
    _tails(lengths, d, tails_x, tails_y, links_x, links_y)
    vx, vy = tails_x[0], tails_y[0]
    length = math.hypot(vx, vy)
    outer_x, outer_y = (tails_x, tails_y) if relative else (links_x, links_y)
    sxx = _dot(outer_x, outer_x, count, buffer)
    sxy = _dot(outer_x, outer_y, count, buffer)
    syy = _dot(outer_y, outer_y, count, buffer)
    r_sq = px**2 + py**2
    # Eq. 2, as manip.selfmotion._place.
    cos_gamma = (r_sq - a1 * a1 - length * length) / (2.0 * a1 * length)
    inverse_length = 1.0 / length if length > 0.0 else 0.0
    slack = REACH_TOLERANCE * (a1 + length)
    low = max(abs(a1 - length) - slack, 0.0)
    high = a1 + length + slack
    reachable = r_sq >= low * low and r_sq <= high * high and length > 0.0
    if cos_gamma != cos_gamma:
        cos_gamma = 0.0
    cos_gamma = min(max(cos_gamma, -1.0), 1.0)
    sin_gamma = branch * math.sqrt(1.0 - cos_gamma * cos_gamma)
    cos_beta = vx * inverse_length
    sin_beta = vy * inverse_length
    cos_q2 = cos_gamma * cos_beta + sin_gamma * sin_beta
    sin_q2 = sin_gamma * cos_beta - cos_gamma * sin_beta
    ux, uy = a1 * cos_q2, -a1 * sin_q2
    if relative:
        wx, wy = ux + vx, uy + vy
    else:
        wx, wy = ux, uy
    a, b, c = sxx + wx * wx, sxy + wx * wy, syy + wy * wy
    if reachable and relative:  # absolute-angle limits have no kernel (plan)
        if restricting[0]:
            shoulder = math.atan2(py, px) - math.atan2(
                length * sin_gamma, a1 + length * cos_gamma
            )
            reachable = _inside(shoulder, lower[0], upper[0])
        if reachable and restricting[1]:
            reachable = _inside(math.atan2(sin_q2, cos_q2), lower[1], upper[1])
        for j in range(count - 1):
            if reachable and restricting[j + 2]:
                reachable = _inside(d[j], lower[j + 2], upper[j + 2])
    # The metric of T′ (manip.selfmotion._metric_of_gram).
    half_difference = 0.5 * (a - c)
    half_difference *= half_difference
    half_difference += b * b
    lambda_max = math.sqrt(half_difference)
    lambda_max += 0.5 * (a + c)
    determinant = minimum(maximum(a * c - b * b, 0.0), lambda_max * lambda_max)
    floor = SINGULAR_FLOOR * lambda_max
    if determinant <= floor * floor:
        determinant = 0.0
    value = metric_of(metric, lambda_max, determinant)
    score = reduce_sign * value if reachable else -math.inf
    w_xx, w_xy, w_yy = _weights(metric, a, b, c)
    w_xx, w_xy, w_yy = reduce_sign * w_xx, reduce_sign * w_xy, reduce_sign * w_yy
    t1x, t1y = ux + vx, uy + vy
    at_base = r_sq == 0.0
    turn = t1x * uy - t1y * ux
    edge = turn == 0.0 and not at_base
    divisor = 1.0 if edge or at_base else turn
    dims = count - 1
    if relative:
        ww_x = w_xx * wx + w_xy * wy
        ww_y = w_xy * wx + w_yy * wy
        # Σ_{j ≥ k} W t′ⱼ · P t′ⱼ from the end, Σ_{2 ≤ j < k} W t′ⱼ from the start.
        suffix = 0.0
        for j in range(count - 1, 0, -1):
            yx = w_xx * tails_x[j] + w_xy * tails_y[j]
            yy = w_xy * tails_x[j] + w_yy * tails_y[j]
            suffix = suffix + (-yx * tails_y[j] + yy * tails_x[j])
            gradient[j - 1] = suffix
        prefix_x = 0.0
        prefix_y = 0.0
        for k in range(dims):
            yx = w_xx * tails_x[k] + w_xy * tails_y[k]
            yy = w_xy * tails_x[k] + w_yy * tails_y[k]
            prefix_x = prefix_x + yx
            prefix_y = prefix_y + yy
            ptk_x, ptk_y = -tails_y[k + 1], tails_x[k + 1]
            dq2 = 0.0 if at_base else (t1x * tails_y[k + 1] - t1y * tails_x[k + 1]) / divisor
            gradient[k] = (
                prefix_x * ptk_x
                + prefix_y * ptk_y
                + gradient[k]
                + ww_x * ptk_x
                + ww_y * ptk_y
                - dq2 * (-ww_x * uy + ww_y * ux)
            )
    else:
        suffix = 0.0
        for j in range(count - 1, 0, -1):
            lx, ly = links_x[j], links_y[j]
            suffix = suffix + (-(w_xx * lx + w_xy * ly) * ly + (w_xy * lx + w_yy * ly) * lx)
            gradient[j - 1] = suffix
        wu_x, wu_y = w_xx * ux + w_xy * uy, w_xy * ux + w_yy * uy
        wu_pu = -wu_x * uy + wu_y * ux
        for k in range(dims):
            ptk_x, ptk_y = -tails_y[k + 1], tails_x[k + 1]
            if at_base:
                gradient[k] = gradient[k] - (wu_x * ptk_x + wu_y * ptk_y)
            else:
                dq2 = (t1x * tails_y[k + 1] - t1y * tails_x[k + 1]) / divisor
                gradient[k] = gradient[k] - dq2 * wu_pu
    if edge:
        for k in range(dims):
            gradient[k] = math.nan
    if at_base:
        # Along the level set ℓ(d) = a₁: ∇f minus its part along ∇ℓ (eq. 6).
        along = links_x  # free again: the along-∇ℓ vector
        for k in range(dims):
            along[k] = _finite((-vx * tails_y[k + 1] + vy * tails_x[k + 1]) / length)
        size = _dot(along, along, dims, buffer)
        part = _dot(gradient, along, dims, buffer) / size if size > 0.0 else 0.0
        for k in range(dims):
            gradient[k] = gradient[k] - part * along[k]
    for k in range(dims):
        gradient[k] = 2.0 * gradient[k]
    return score


@njit(cache=True, inline="always")
def _finite(value: float) -> float:
    """``np.nan_to_num``: NaN to 0, ±inf to the largest finite float."""
    if value != value:
        return 0.0
    if value == math.inf:
        return 1.7976931348623157e308
    if value == -math.inf:
        return -1.7976931348623157e308
    return value


@njit(cache=True, error_model="numpy")
def _sum(values, n: int) -> float:
    """``np.sum`` of ``values[:n]`` in NumPy's order (its pairwise sum: eight accumulators
    from eight terms on, ``n ≤ 128``), so that the kernel's sums round as the reference's."""
    if n < 8:
        total = 0.0
        for i in range(n):
            total += values[i]
        return total
    r0, r1, r2, r3 = values[0], values[1], values[2], values[3]
    r4, r5, r6, r7 = values[4], values[5], values[6], values[7]
    i = 8
    while i < n - n % 8:
        r0 += values[i]
        r1 += values[i + 1]
        r2 += values[i + 2]
        r3 += values[i + 3]
        r4 += values[i + 4]
        r5 += values[i + 5]
        r6 += values[i + 6]
        r7 += values[i + 7]
        i += 8
    total = ((r0 + r1) + (r2 + r3)) + ((r4 + r5) + (r6 + r7))
    while i < n:
        total += values[i]
        i += 1
    return total


@njit(cache=True, inline="always", error_model="numpy")
def _dot(a, b, n: int, buffer) -> float:
    for k in range(n):
        buffer[k] = a[k] * b[k]
    return _sum(buffer, n)


@njit(cache=True, inline="always", error_model="numpy")
def _matrix_row(matrix, row: int, vector) -> float:
    """Row ``row`` of ``H v``, summed over the columns in order (:func:`manip.selfmotion.
    _matrix_vector`)."""
    total = matrix[row, 0] * vector[0]
    for column in range(1, vector.shape[0]):
        total += matrix[row, column] * vector[column]
    return total


@njit(cache=True, inline="always", error_model="numpy")
def _norm(vector, buffer) -> float:
    return math.sqrt(_dot(vector, vector, vector.shape[0], buffer))


@njit(cache=True, inline="always", error_model="numpy")
def _first_length(gradient, buffer) -> float:
    length = FIRST_STEP / _norm(gradient, buffer)
    return length if math.isfinite(length) else 0.0


@njit(cache=True, inline="always", error_model="numpy")
def _reset(inverse_hessian) -> None:
    dims = inverse_hessian.shape[0]
    for i in range(dims):
        for j in range(dims):
            inverse_hessian[i, j] = 1.0 if i == j else 0.0


@njit(cache=True, error_model="numpy")
def _project_length(lengths, full_turn, close_enough, trial, wanted, tails_x, tails_y,
                    links_x, links_y, step_vector, buffer) -> None:  # fmt: skip
    """``trial`` moved by Newton's method onto the distal length ``wanted`` (eq. 6), in place,
    its full-turn joints wrapped: :func:`manip.selfmotion._project_length` for one row."""
    dims = trial.shape[0]
    for _ in range(NEWTON_ITERATIONS):
        _tails(lengths, trial, tails_x, tails_y, links_x, links_y)
        vx, vy = tails_x[0], tails_y[0]
        length = math.hypot(vx, vy)
        error = length - wanted
        if not abs(error) > close_enough:
            break
        for k in range(dims):
            step_vector[k] = (-vx * tails_y[k + 1] + vy * tails_x[k + 1]) / length
        step = error / _dot(step_vector, step_vector, dims, buffer)
        if not math.isfinite(step):
            step = 0.0
        for k in range(dims):
            trial[k] -= step * _finite(step_vector[k])
    for k in range(dims):
        if full_turn[k]:
            trial[k] = wrap_angle(trial[k])


@njit(cache=True, parallel=True, nogil=True, error_model="numpy")
def ascend(lengths, relative, restricting, lower, upper, distal_lower, distal_upper, bounded,
           full_turn, close_enough, metric, reduce_sign, score, d, branch, targets,
           steps):  # fmt: skip
    """Every row's ascent (see the module docstring), in place on ``score: (R,)`` and
    ``d: (R, n − 2)``; returns whether each row converged, ``(R,)``."""
    rows, dims = d.shape
    count = dims + 1
    a1 = lengths[0]
    converged = np.zeros(rows, dtype=np.bool_)
    for row in prange(rows):
        tails_x = np.empty(count)
        tails_y = np.empty(count)
        links_x = np.empty(count)
        links_y = np.empty(count)
        gradient = np.empty(dims)
        trial_gradient = np.empty(dims)
        direction = np.empty(dims)
        trial = np.empty(dims)
        s_step = np.empty(dims)
        y_change = np.empty(dims)
        hy = np.empty(dims)
        step_vector = np.empty(dims)
        buffer = np.empty(max(count, dims))
        inverse_hessian = np.empty((dims, dims))
        px, py = targets[row, 0], targets[row, 1]
        sign = branch[row]
        position = d[row]
        radius = math.hypot(px, py)
        shell_low, shell_high = abs(radius - a1), radius + a1
        alive = math.isfinite(score[row])
        done = not alive
        chart_gradient(lengths, relative, restricting, lower, upper, metric, reduce_sign,
                       position, sign, px, py, gradient, tails_x, tails_y, links_x,
                       links_y, buffer)  # fmt: skip
        _reset(inverse_hessian)
        fresh = True
        length = _first_length(gradient, buffer) if alive else 0.0
        for _ in range(steps):
            if done:
                break
            for i in range(dims):
                direction[i] = _matrix_row(inverse_hessian, i, gradient)
            slope = _dot(direction, gradient, dims, buffer)
            if not (math.isfinite(slope) and slope > 0.0):
                if fresh:  # a flat or undefined gradient
                    done = True
                else:  # H lost its way: start again from I
                    _reset(inverse_hessian)
                    fresh = True
                    length = _first_length(gradient, buffer)
                continue
            direction_norm = _norm(direction, buffer)
            span = length * direction_norm
            scale = minimum(length, length * LARGEST_STEP / span)
            for k in range(dims):
                trial[k] = position[k] + scale * direction[k]
            _tails(lengths, trial, tails_x, tails_y, links_x, links_y)
            trial_length = math.hypot(tails_x[0], tails_y[0])
            if trial_length < shell_low or trial_length > shell_high:
                margin = SHELL_MARGIN * (shell_high - shell_low)
                wanted = min(max(trial_length, shell_low + margin), shell_high - margin)
                _project_length(lengths, full_turn, close_enough, trial, wanted, tails_x,
                                tails_y, links_x, links_y, step_vector, buffer)  # fmt: skip
            for k in range(dims):
                if bounded[k]:
                    trial[k] = min(max(trial[k], distal_lower[k]), distal_upper[k])
            trial_score = chart_gradient(lengths, relative, restricting, lower, upper, metric,
                                         reduce_sign, trial, sign, px, py, trial_gradient,
                                         tails_x, tails_y, links_x, links_y,
                                         buffer)  # fmt: skip
            if trial_score > score[row]:
                finite = True
                for k in range(dims):
                    finite = finite and math.isfinite(trial_gradient[k])
                for k in range(dims):
                    s_step[k] = trial[k] - position[k]
                    y_change[k] = gradient[k] - trial_gradient[k] if finite else 0.0
                curvature = _dot(s_step, y_change, dims, buffer)
                update = finite and curvature > (
                    1e-12 * _norm(s_step, buffer) * _norm(y_change, buffer)
                )
                if update:
                    if fresh:  # H₀ = (sᵀy / yᵀy) I before the first update (eq. 6.20)
                        factor = curvature / _dot(y_change, y_change, dims, buffer)
                        for i in range(dims):
                            for j in range(dims):
                                inverse_hessian[i, j] = factor if i == j else 0.0
                    rho = 1.0 / curvature
                    for i in range(dims):
                        hy[i] = _matrix_row(inverse_hessian, i, y_change)
                    yhy = _dot(y_change, hy, dims, buffer)
                    for i in range(dims):
                        for j in range(dims):
                            inverse_hessian[i, j] = (
                                inverse_hessian[i, j]
                                - rho * (s_step[i] * hy[j] + hy[i] * s_step[j])
                                + (rho * rho * yhy + rho) * s_step[i] * s_step[j]
                            )
                    fresh = False
                for k in range(dims):
                    position[k] = trial[k]
                    gradient[k] = trial_gradient[k]
                score[row] = trial_score
                length = 1.0  # the full quasi-Newton step next
            else:
                length *= SHRINK
                if length * direction_norm < CONVERGED_STEP:
                    if fresh:
                        done = True
                    else:
                        _reset(inverse_hessian)
                        fresh = True
                        length = _first_length(gradient, buffer)
        converged[row] = done
    return converged
