"""Rerun primitives every view shares: the recording's life cycle, the y-up world, colours,
draw orders and radii, heat maps and their view, markers and time series. Pure functions over
NumPy arrays.

Every function takes an explicit :class:`rerun.RecordingStream` (never the global one), so
several jobs can record in one process. Nothing here imports ``manip`` or hydra. The views
built on these are :mod:`runner.writers.workspace_view`, :mod:`runner.writers.tracking_view`
and the sweep's (:mod:`runner.sweep.view`).

Life cycle (rerun-sdk 0.41)::

    rec = open_recording("manip", "workspace rr manipulability", {"arm.name": "rr", ...})
    log_heatmap(rec, ..., root="workspace")  # any log_* functions of the views, in any order
    save_recording(rec, path, workspace_view.workspace_blueprint("manipulability"))

A new ``RecordingStream`` starts on a buffered in-memory sink; ``save()`` drains that buffer into
the file before streaming the rest, so data logged before :func:`save_recording` is in the file
(the tests check this). :func:`save_recording` flushes and disconnects, which writes the footer:
the file is complete when it returns, and ``rec`` must not be logged to afterwards.

The y-up world
--------------
Rerun's 2D views are y-down. Each spatial view has its origin at a root entity (e.g.
``workspace`` or ``tracking``) whose only child ``<root>/world`` carries a static
``Transform3D(scale=[1, -1, 1])`` (:func:`log_y_up`); everything spatial is logged under that
child in world coordinates (x right, y up). A transform on a view's origin entity itself would
be ignored. The spatial views have a solid dark background (:data:`NO_DATA_COLOR`), whatever
the theme.

Static styling (colours, names, radii, series styles) is logged once per entity; bulk temporal
data goes through ``send_columns`` with whole arrays, never a Python loop over time steps.
"""

from __future__ import annotations

import json
import os
import pathlib
import uuid
import weakref
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Literal

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

if TYPE_CHECKING:
    import pyarrow as pa

__all__ = [
    "MARKER_COLOR",
    "NO_DATA_COLOR",
    "PALETTE",
    "as_points",
    "close_recording",
    "heatmap_view",
    "log_heatmap",
    "log_points",
    "log_time_series",
    "log_y_up",
    "open_recording",
    "palette_color",
    "save_recording",
    "stream_recording",
    "strips_column",
    "time_indexes",
]

TIME_TIMELINE = "time"
STEP_TIMELINE = "step"
PROPERTIES_NAME = "config"

#: Tableau-10 colours (RGB, uint8), used for rollouts, series and arms.
PALETTE = np.array(
    [
        [31, 119, 180],
        [255, 127, 14],
        [44, 160, 44],
        [214, 39, 40],
        [148, 103, 189],
        [140, 86, 75],
        [227, 119, 194],
        [127, 127, 127],
        [188, 189, 34],
        [23, 190, 207],
    ],
    dtype=np.uint8,
)
MARKER_COLOR = np.array([255, 255, 255], dtype=np.uint8)
#: Colours of an ellipse's major and minor principal semi-axes (workspace and tracking views).
MAJOR_AXIS_COLOR = np.array([255, 127, 14], dtype=np.uint8)
MINOR_AXIS_COLOR = np.array([23, 190, 207], dtype=np.uint8)
#: Colour of heat-map cells without data, also the background of the spatial views.
NO_DATA_COLOR = np.array([40, 40, 40], dtype=np.uint8)

# 2D draw order, one scale for every view: higher is drawn on top.
DRAW_HEATMAP = -10.0
DRAW_NO_DATA = -9.0
DRAW_BOUNDARY = 20.0
DRAW_ELLIPSES = 25.0
DRAW_PATHS = 28.0
DRAW_TRACKING_ELLIPSE = 29.0
DRAW_ARM = 30.0
DRAW_MARKERS = 40.0

# Opacity of the no-data mask over a heat map (see log_heatmap).
NO_DATA_OPACITY = 0.999

# Radii in UI points (screen-size, independent of the workspace's scale).
LINE_RADIUS = rr.Radius.ui_points(1.0)
ARM_LINE_RADIUS = rr.Radius.ui_points(2.5)
JOINT_RADIUS = rr.Radius.ui_points(4.0)
MARKER_RADIUS = rr.Radius.ui_points(6.0)


# ---------------------------------------------------------------------------------------------
# Recording life cycle
# ---------------------------------------------------------------------------------------------


def open_recording(
    application_id: str,
    recording_name: str,
    properties: Mapping[str, object],
    *,
    recording_id: str | None = None,
) -> rr.RecordingStream:
    """A new (non-global) recording named ``recording_name`` with ``properties`` stored.

    ``properties`` is a flat mapping of dotted config keys to scalars or strings, e.g.
    ``{"arm.name": "rr", "controller.gain": 5.0}``; it is sent as one recording property
    ``config`` (an ``AnyValues`` with one component per key, read back under
    ``/__properties/config``). Every value is stored as text (see :func:`_property_value`).

    The stream buffers in memory until :func:`save_recording`.
    """
    rec = rr.RecordingStream(
        application_id,
        recording_id=recording_id if recording_id is not None else uuid.uuid4().hex,
    )
    rec.send_recording_name(recording_name)
    if properties:
        values = {key: _property_value(value) for key, value in properties.items()}
        rec.send_property(PROPERTIES_NAME, rr.AnyValues(**values))
    return rec


def stream_recording(
    rec: rr.RecordingStream, path: pathlib.Path, blueprint: rrb.BlueprintLike | None
) -> None:
    """From now on, keep what is logged to ``rec`` for ``path`` (with ``blueprint`` as default).

    What was logged before goes first. Rerun encodes what it keeps when the stream is read,
    on the reading thread (:func:`close_recording`: for a 2000² heat map most of its time),
    and :func:`close_recording` writes the file. Not
    rerun's file sink (``rec.save``): on a full disk it logs the error and its flush then
    blocks forever (rerun 0.41); here the write is this process's, and fails with ENOSPC.
    """
    path = pathlib.Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    stream = rec.binary_stream()
    if blueprint is not None:
        rec.send_blueprint(blueprint, make_active=True, make_default=True)
    _STREAMS[rec] = (stream, path)


def close_recording(rec: rr.RecordingStream) -> None:
    """Flush ``rec``, close it (footer written) and write its file, synced to the disk; log
    nothing afterwards."""
    rec.flush()
    rec.disconnect()
    entry = _STREAMS.pop(rec, None)
    if entry is None:
        return
    stream, path = entry
    data = stream.read(flush=True) or b""
    with open(path, "wb") as file:
        file.write(data)
        file.flush()
        os.fsync(file.fileno())


#: The encoded stream of each recording being kept for its file, and the file.
_STREAMS: weakref.WeakKeyDictionary[rr.RecordingStream, tuple[rr.BinaryStream, pathlib.Path]] = (
    weakref.WeakKeyDictionary()
)


def save_recording(
    rec: rr.RecordingStream, path: pathlib.Path, blueprint: rrb.BlueprintLike | None
) -> None:
    """Write everything logged to ``rec`` so far to ``path``, with ``blueprint`` as default.

    In rerun 0.41 ``save()`` drains the data buffered before the call into the file, so this
    can run after all the logging. The stream is flushed and disconnected before returning,
    which closes the file with its footer; log nothing to ``rec`` afterwards.
    """
    stream_recording(rec, path, blueprint)
    close_recording(rec)


# ---------------------------------------------------------------------------------------------
# Shared drawing
# ---------------------------------------------------------------------------------------------


# World entities already flipped per recording, so the flip is logged once per recording.
_Y_UP_LOGGED: weakref.WeakKeyDictionary[rr.RecordingStream, set[str]] = weakref.WeakKeyDictionary()


def log_y_up(rec: rr.RecordingStream, world: str) -> None:
    """Make ``world`` (a child of a view origin) y-up by a static y flip, once per recording."""
    done = _Y_UP_LOGGED.setdefault(rec, set())
    if world not in done:
        rec.log(world, rr.Transform3D(scale=[1.0, -1.0, 1.0]), static=True)
        done.add(world)


def image_buffer(pixels: np.ndarray) -> rr.components.ImageBufferBatch:
    """The bytes of the C-contiguous ``pixels`` as an image's buffer, without copying them.

    ``rr.Image`` and ``rr.DepthImage`` copy their array twice (``tobytes`` and again into
    arrow): for a 2000² heat map that is 64 MB of fresh memory, page faults included, on the
    job's own thread. The buffer is the same arrow array either way
    (``tests/runner/test_recording.py``).
    """
    import pyarrow as pa

    flat = pa.array(np.ascontiguousarray(pixels).reshape(-1).view(np.uint8))  # zero-copy
    offsets = pa.array([0, len(flat)], type=pa.int32())
    item = pa.list_(pa.field("item", pa.uint8(), nullable=False))
    return rr.components.ImageBufferBatch(pa.ListArray.from_arrays(offsets, flat, type=item))


def log_heatmap(
    rec: rr.RecordingStream,
    values: np.ndarray,
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    metric_name: str,
    *,
    value_range: tuple[float, float] | None = None,
    colormap: str = "Viridis",
    root: str,
    legend: bool = True,
    axes: bool = True,
) -> None:
    """A metric sampled on a grid as a colour-mapped image placed in world coordinates, with its
    colour bar (``legend``, :func:`log_color_legend` at :func:`color_legend_box`) and round
    ticks of x and y under and left of it (``axes``, :func:`log_axis_ticks`).

    The image goes to ``<root>/world/heatmap`` (``root`` is a view origin: ``workspace`` in a
    job's recording, one per job and one per design plot in a sweep's).

    ``values`` is ``(ny, nx)``; sample ``(i, j)`` is at ``x = x_range[0] + j dx``,
    ``y = y_range[0] + i dy`` with ``dx = (x_range[1] - x_range[0]) / (nx - 1)`` (the grid of
    ``np.linspace(*x_range, nx)`` and ``np.linspace(*y_range, ny)``), so row 0 is the bottom.
    Each pixel is centred on its sample.

    The values are a ``DepthImage`` (rerun colour-maps it and shows the value under the cursor).
    Its colour scale spans ``value_range``, by default the finite min and max (rerun's own guess
    maps data within [0, 1] to [0, 1] and within [0, 255] to [0, 255]). Rerun 0.41 draws NaN
    in a colour-mapped image as an opaque colour (the top of the map), so non-finite samples
    (outside the reachable set) are drawn at the low end of the map (so no bright seam shows
    where the mask's edges and the image's fall apart; hovering one reports that value) and
    covered by a child image ``heatmap/no_data``: opaque
    :data:`NO_DATA_COLOR` there, transparent elsewhere. :func:`heatmap_view` paints the
    view's background in that colour and makes the mask non-interactive, so no data is blank.
    """
    original = values
    values = np.asarray(values, dtype=np.float32)  # (ny, nx)
    if values.ndim != 2:
        raise ValueError(f"values must be (ny, nx), got shape {values.shape}")
    values = np.ascontiguousarray(values)
    ny, nx = values.shape
    x0, x1 = (float(v) for v in x_range)
    y0, y1 = (float(v) for v in y_range)
    dx = (x1 - x0) / (nx - 1) if nx > 1 else (x1 - x0 or 1.0)
    dy = (y1 - y0) / (ny - 1) if ny > 1 else (y1 - y0 or 1.0)

    finite = np.isfinite(values)
    if value_range is None:
        # fmin/fmax skip NaN in one pass each; only an inf (a condition number at a
        # singularity) needs the gather of the finite values.
        lo, hi = float(np.fmin.reduce(values, axis=None)), float(np.fmax.reduce(values, axis=None))
        if not (np.isfinite(lo) and np.isfinite(hi)) and finite.any():
            lo, hi = float(values[finite].min()), float(values[finite].max())
        value_range = (lo, hi) if finite.any() else (0.0, 1.0)
    lo, hi = value_range
    if not hi > lo:
        lo, hi = lo - 0.5, hi + 0.5

    # Non-finite cells at the low end: the viewer draws NaN at the top of the map, and where
    # the mask's cell edges and the image's fall a sub-pixel apart that bright colour showed
    # as 1-px seams along the reach boundary and the image's rim. In place where ``values``
    # is this function's own float32 copy.
    depth = values
    if not finite.all():
        if depth is original:
            depth = depth.copy()
        np.copyto(depth, np.float32(lo), where=~finite)
    world = f"{root}/world"
    log_y_up(rec, world)
    rec.log(
        f"{world}/heatmap",
        # Image space: pixel (row i, col j) covers [j, j + 1] x [i, i + 1].
        rr.Transform3D(translation=[x0 - 0.5 * dx, y0 - 0.5 * dy, 0.0], scale=[dx, dy, 1.0]),
        rr.DepthImage.from_fields(
            buffer=image_buffer(depth),
            format=rr.components.ImageFormat(width=nx, height=ny, channel_datatype="F32"),
            meter=1.0,
            colormap=colormap,
            depth_range=(lo, hi),
            draw_order=DRAW_HEATMAP,
            magnification_filter="Nearest",
        ),
        rr.AnyValues(
            metric=metric_name,
            value_min=lo,
            value_max=hi,
            x_range=np.array([x0, x1]),
            y_range=np.array([y0, y1]),
        ),
        static=True,
    )
    if not finite.all():
        # (ny, nx, RGBA): transparent, or opaque NO_DATA_COLOR. One select over 32-bit pixels
        # (the four bytes of a colour as one word), not a masked write into the RGBA array.
        no_data = np.array([*NO_DATA_COLOR, 255], dtype=np.uint8).view(np.uint32)[0]
        mask = np.where(finite, np.uint32(0), no_data).view(np.uint8).reshape(ny, nx, 4)
        rec.log(
            f"{world}/heatmap/no_data",
            rr.Image.from_fields(
                buffer=image_buffer(mask),
                format=rr.components.ImageFormat(
                    width=nx, height=ny, color_model="RGBA", channel_datatype="U8"
                ),
                # The viewer's fallback opacity for an image stacked on another is 0.5, and at
                # exactly 1.0 it draws the image opaque, ignoring per-pixel alpha.
                opacity=NO_DATA_OPACITY,
                draw_order=DRAW_NO_DATA,
                magnification_filter="Nearest",
            ),
            static=True,
        )
    if axes:
        x_ticks, y_ticks = axis_ticks(x0, x1), axis_ticks(y0, y1)
        x_ticks = x_ticks[(x_ticks >= x0 - 1e-9) & (x_ticks <= x1 + 1e-9)]
        y_ticks = y_ticks[(y_ticks >= y0 - 1e-9) & (y_ticks <= y1 + 1e-9)]
        log_axis_ticks(
            rec, world, x_ticks, y_ticks, at_y=y0 - 0.03 * (y1 - y0), at_x=x0 - 0.03 * (x1 - x0)
        )
    if legend:
        legend_x, legend_y = color_legend_box((x0, x1), (y0, y1))
        log_color_legend(rec, world, (lo, hi), legend_x, legend_y, metric_name, colormap=colormap)


def heatmap_view(
    metric_name: str,
    *,
    root: str,
    name: str | None = None,
    x_range: tuple[float, float] | None = None,
    y_range: tuple[float, float] | None = None,
) -> rrb.Spatial2DView:
    """A y-up 2D view of ``root``: a :func:`log_heatmap` and what is drawn over it (a workspace
    job's boundary, ellipses, arms, markers; a design plot's labels).

    The background is :data:`NO_DATA_COLOR`, so heat-map cells without data look blank.
    ``x_range``/``y_range`` (world coordinates), when both given, set the initial visible
    bounds, widened right to the heat map's colour bar (:func:`with_color_legend`).
    """
    bounds = None
    if x_range is not None and y_range is not None:
        x_range = with_color_legend(x_range)
        # The view's origin is y-down: world y in [y0, y1] is view y in [-y1, -y0].
        bounds = rrb.VisualBounds2D(
            x_range=(float(x_range[0]), float(x_range[1])),
            y_range=(-float(y_range[1]), -float(y_range[0])),
        )
    return rrb.Spatial2DView(
        origin=root,
        contents=f"{root}/**",
        name=name or f"{metric_name} over the workspace",
        background=rrb.Background(kind="SolidColor", color=NO_DATA_COLOR),
        visual_bounds=bounds,
        # Hovering the heat map reports the DepthImage's value, not the mask's pixel.
        overrides={f"{root}/world/heatmap/no_data": rrb.EntityBehavior(interactive=False)},
    )


def log_points(
    rec: rr.RecordingStream,
    entity: str,
    points: np.ndarray,
    labels: Sequence[str] | None = None,
    *,
    frame: str,
    color: Sequence[int] | None = None,
    radius: float | None = None,
) -> None:
    """Static markers ``points`` ``(M, 2)`` at ``<frame>/<entity>`` (e.g. ``markers/argmin``).

    ``frame`` is the y-up world entity of a view (:func:`log_y_up`), e.g.
    :data:`runner.writers.workspace_view.WORKSPACE_WORLD`; ``radius`` in UI points (default
    that of the extrema's markers).
    """
    points = as_points(points, "points")  # (M, 2)
    if labels is not None and len(labels) != len(points):
        raise ValueError(f"{len(labels)} labels for {len(points)} points")
    rgb = MARKER_COLOR if color is None else np.asarray(color, dtype=np.uint8)
    log_y_up(rec, frame)
    rec.log(
        f"{frame}/{entity}",
        rr.Points2D(
            points,
            colors=rgb,
            radii=MARKER_RADIUS if radius is None else rr.Radius.ui_points(radius),
            labels=None if labels is None else list(labels),
            show_labels=labels is not None,
            draw_order=DRAW_MARKERS,
        ),
        static=True,
    )


def time_indexes(
    t: np.ndarray, *, with_step: bool, steps: np.ndarray | None = None
) -> list[rr.TimeColumn]:
    """Index columns ``time`` (duration, seconds) and optionally ``step`` for ``t`` ``(T,)``.

    ``steps`` are the samples' step numbers (default ``0 … T-1``; a decimated series or a
    selection of flagged steps passes its own). The columns of the last few distinct
    ``(t, steps)`` are kept and given again (a tracking view sends a dozen series per
    rollout on the same instants; rerun reads an index column, never changes it).
    """
    t = np.asarray(t, dtype=np.float64)  # (T,)
    if t.ndim != 1:
        raise ValueError(f"t must be (T,), got shape {t.shape}")
    if with_step:
        steps = np.arange(len(t)) if steps is None else np.asarray(steps)
        if steps.shape != t.shape:
            raise ValueError(f"steps must be like t {t.shape}, got shape {steps.shape}")
        steps = steps.astype(np.int64)
    key = (t.tobytes(), None if not with_step else steps.tobytes())  # type: ignore[union-attr]
    indexes = _TIME_INDEXES.pop(key, None)
    if indexes is None:
        # Round to whole nanoseconds: TimeColumn truncates t * 1e9 (2.05 s -> 2049999999 ns).
        nanos = np.rint(t * 1e9).astype("timedelta64[ns]")  # (T,)
        indexes = [rr.TimeColumn(TIME_TIMELINE, duration=nanos)]
        if with_step:
            indexes.append(rr.TimeColumn(STEP_TIMELINE, sequence=steps))
    _TIME_INDEXES[key] = indexes  # the most recent last
    while len(_TIME_INDEXES) > _TIME_INDEXES_KEPT:
        del _TIME_INDEXES[next(iter(_TIME_INDEXES))]
    return list(indexes)


#: The index columns of the last few distinct ``(t, steps)`` (:func:`time_indexes`).
_TIME_INDEXES: dict[tuple[bytes, bytes | None], list[rr.TimeColumn]] = {}
_TIME_INDEXES_KEPT = 4


def strips_column(strips: np.ndarray) -> pa.Array:
    """``T`` line strips of ``P`` points each, ``strips: (T, P, 2)``, as the arrow array of
    ``LineStrip2D`` that rerun builds from them (float32 points, offsets ``0, P, 2P, …``), for
    ``rr.LineStrips2D.columns(strips=...)``: rerun 0.41 makes the offsets with a Python loop
    over the strips."""
    import pyarrow as pa
    from rerun.components import LineStrip2DBatch
    from rerun.encodings import Vec2DBatch

    strips = np.asarray(strips, dtype=np.float64)
    if strips.ndim != 3 or strips.shape[2] != 2:
        raise ValueError(f"strips must be (T, P, 2), got shape {strips.shape}")
    count, points, _ = strips.shape
    inner = Vec2DBatch(strips.reshape(-1, 2)).as_arrow_array()
    offsets = np.arange(0, count * points + 1, points, dtype=np.int32)
    return pa.ListArray.from_arrays(offsets, inner, type=LineStrip2DBatch._ARROW_DATATYPE)


def log_time_series(
    rec: rr.RecordingStream,
    entity: str,
    t: np.ndarray,
    values: np.ndarray,
    names: Sequence[str],
    *,
    colors: np.ndarray | None = None,
    style: Literal["lines", "points"] = "lines",
    with_step: bool = True,
    steps: np.ndarray | None = None,
    visible: Sequence[bool] | None = None,
    widths: np.ndarray | None = None,
    marker_size: float = 2.0,
    marker: str = "circle",
) -> None:
    """``C`` scalar series over time at ``entity`` as one ``send_columns`` call of ``T`` rows.

    ``t`` is ``(T,)`` in seconds, ``values`` ``(T,)`` or ``(T, C)``, ``names`` the ``C`` series
    names, ``steps`` the step numbers (default ``0 … T-1``). Names and colours (``(C, 3)``
    uint8, default the palette) are logged once as static ``SeriesLines``, or ``SeriesPoints``
    for ``style="points"`` (e.g. 0/1 singularity flags). ``visible`` (``C`` flags, default
    all) says which series are drawn when the recording opens; the others are a click on
    their name in the legend, or in the selection panel, away. ``widths`` (``C`` line widths in
    UI points, default 1.5 each), ``marker`` (a ``MarkerShape`` name) and ``marker_size`` style
    lines and points.
    """
    values = np.asarray(values, dtype=np.float64)
    if values.ndim == 1:
        values = values[:, None]  # (T, 1)
    if values.ndim != 2:
        raise ValueError(f"values must be (T,) or (T, C), got shape {values.shape}")
    num_steps, num_series = values.shape
    if len(names) != num_series:
        raise ValueError(f"{len(names)} names for {num_series} series")
    indexes = time_indexes(t, with_step=with_step, steps=steps)
    if len(indexes[0].times) != num_steps:
        raise ValueError(f"t has {len(indexes[0].times)} steps, values {num_steps}")
    if colors is None:
        colors = PALETTE[np.arange(num_series) % len(PALETTE)]  # (C, 3)
    if visible is not None and len(visible) != num_series:
        raise ValueError(f"{len(visible)} visibility flags for {num_series} series")
    shown = None if visible is None else [bool(v) for v in visible]

    if style == "lines":
        series: rr.SeriesLines | rr.SeriesPoints = rr.SeriesLines(
            colors=colors,
            names=list(names),
            widths=np.full(num_series, 1.5) if widths is None else np.asarray(widths, float),
            visible_series=shown,
        )
    elif style == "points":
        series = rr.SeriesPoints(
            colors=colors,
            names=list(names),
            markers=[marker] * num_series,
            marker_sizes=np.full(num_series, marker_size),
            visible_series=shown,
        )
    else:
        raise ValueError(f"style must be 'lines' or 'points', got {style!r}")
    rec.log(entity, series, static=True)
    rec.send_columns(entity, indexes=indexes, columns=rr.Scalars.columns(scalars=values))


def palette_color(index: int) -> np.ndarray:
    """Colour ``(3,)`` number ``index`` of :data:`PALETTE`, cycling through it."""
    return PALETTE[index % len(PALETTE)]


# ---------------------------------------------------------------------------------------------
# Helpers
# ---------------------------------------------------------------------------------------------


def as_points(points: np.ndarray, name: str) -> np.ndarray:
    """``points`` as a float64 ``(M, 2)`` array, or a ``ValueError`` naming ``name``."""
    array = np.asarray(points, dtype=np.float64)
    if array.ndim != 2 or array.shape[1] != 2:
        raise ValueError(f"{name} must be (M, 2), got shape {array.shape}")
    return array


def _property_value(value: object) -> str:
    """A config value as the text stored in the recording's properties.

    Text, because ``rr.AnyValues`` fixes a component's type process-wide on first use: a sweep
    run in one process whose jobs give a key different types (``null`` in one job, a number or
    a list in the next) would otherwise lose that key with a warning. Strings stay as they are,
    everything else is JSON (``null``, ``5.0``, ``true``, ``[1.0, 0.8]``).
    """
    if isinstance(value, str):
        return value
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, np.ndarray):
        value = value.tolist()
    try:
        return json.dumps(value)
    except TypeError:
        return str(value)


# ---------------------------------------------------------------------------------------------
# Plot helpers: component styles, robust ranges, reference lines, axis ticks, colour legends
# ---------------------------------------------------------------------------------------------

#: Colour of reference lines (tolerances, limits, optima) and of drawn axes and tick labels:
#: mid grey, readable on the viewer's dark plots and on the dark spatial background.
REFERENCE_COLOR = np.array([170, 170, 170], dtype=np.uint8)


def component_styles(color: np.ndarray, count: int) -> tuple[np.ndarray, np.ndarray]:
    """Colours ``(C, 3)`` and line widths ``(C,)`` of the ``C = count`` components of one
    rollout's series (q1, q2, q3; |e|, |e2|): all in the rollout's hue, the first darkest and
    thinnest, the last lightest and widest, so that the components of one rollout are told apart
    while its colour still names the rollout (Rerun 0.41's series lines have no dash pattern)."""
    color = np.asarray(color, dtype=np.float64)  # (3,)
    position = np.linspace(0.0, 1.0, count) if count > 1 else np.full(1, 0.5)  # (C,)
    # Darken to 55 % at the first component, lighten to 45 % white at the last.
    dark = color * (0.55 + 0.9 * position[:, None])
    light = color + (255.0 - color) * (0.9 * position[:, None] - 0.45)
    shaded = np.where(position[:, None] <= 0.5, dark, light)
    colors = np.clip(np.rint(shaded), 0, 255).astype(np.uint8)  # (C, 3)
    widths = 1.0 + 2.5 * position  # (C,)
    return colors, widths


def robust_range(
    values: np.ndarray,
    *,
    quantiles: tuple[float, float] = (0.01, 0.99),
    include: Sequence[float] = (),
    headroom: float = 0.35,
    floor: float | None = None,
) -> tuple[float, float]:
    """A y range for a plot of ``values`` (any shape) that an outlier does not set.

    From the ``quantiles`` of the finite values (a start-up spike of a few samples lies beyond
    the 99th percentile and is cut off instead of flattening the rest), widened to every value
    of ``include`` (reference lines: tolerances, limits), padded 8 % below and ``headroom``
    above (the room the plot's legend, top right, takes) and clipped below at ``floor``.
    """
    finite = np.asarray(values, dtype=np.float64).ravel()
    finite = finite[np.isfinite(finite)]
    extra = np.asarray([v for v in include if np.isfinite(v)], dtype=np.float64)
    if finite.size:
        low, high = (float(v) for v in np.quantile(finite, quantiles))
    elif extra.size:
        low, high = float(extra.min()), float(extra.max())
    else:
        low, high = 0.0, 1.0
    if extra.size:
        low, high = min(low, float(extra.min())), max(high, float(extra.max()))
    span = high - low if high > low else max(abs(high), 1.0) * 0.1
    low, high = low - 0.08 * span, high + headroom * span
    if floor is not None:
        low = max(low, floor)
    return low, high


def log_reference_lines(
    rec: rr.RecordingStream,
    entity: str,
    t_range: tuple[float, float],
    levels: Sequence[float],
    names: Sequence[str],
    *,
    widths: Sequence[float] | None = None,
) -> None:
    """Horizontal reference lines over ``t_range`` (seconds) in a time plot: ``levels[i]``
    named ``names[i]`` (the controller's singular tolerance, a joint's limits), in
    :data:`REFERENCE_COLOR`, as a series of two samples each at ``entity`` (timelines ``time``
    and ``step``: step 0 and the last step are the two ends, so the line spans every view of
    the step timeline too)."""
    levels = np.asarray(levels, dtype=np.float64)  # (C,)
    if levels.ndim != 1 or len(levels) != len(names):
        raise ValueError(f"{len(names)} names for levels of shape {levels.shape}")
    start, stop = (float(v) for v in t_range)
    log_time_series(
        rec,
        entity,
        np.array([start, stop]),
        np.tile(levels, (2, 1)),  # (2, C)
        list(names),
        colors=np.tile(REFERENCE_COLOR, (len(levels), 1)),
        widths=None if widths is None else np.asarray(widths, dtype=np.float64),
        steps=np.array([0, 1]) if stop == start else None,
    )


def axis_ticks(low: float, high: float, count: int = 6) -> np.ndarray:
    """About ``count`` round tick values (steps of 1, 2, 2.5 or 5 × 10^k) from the last one at
    or below ``low`` to the first one at or above ``high``."""
    if not high > low:
        return np.array([low])
    raw = (high - low) / max(count - 1, 1)
    magnitude = 10.0 ** np.floor(np.log10(raw))
    step = next(m * magnitude for m in (1.0, 2.0, 2.5, 5.0, 10.0) if m * magnitude >= raw * 0.999)
    first = np.floor(low / step + 1e-9) * step
    last = np.ceil(high / step - 1e-9) * step
    ticks = np.arange(first, last + 0.5 * step, step)
    return np.round(ticks, 12)


def log_axis_ticks(
    rec: rr.RecordingStream,
    frame: str,
    x_ticks: np.ndarray,
    y_ticks: np.ndarray,
    *,
    at_y: float,
    at_x: float,
    x_labels: Sequence[str] | None = None,
    y_labels: Sequence[str] | None = None,
) -> None:
    """Axis tick labels in a spatial view (which draws no axes): ``x_ticks`` labelled along the
    line ``y = at_y``, ``y_ticks`` along ``x = at_x`` (world coordinates of the y-up ``frame``),
    at ``<frame>/axis_x`` and ``<frame>/axis_y``, with short tick marks."""
    x_ticks = np.asarray(x_ticks, dtype=np.float64)
    y_ticks = np.asarray(y_ticks, dtype=np.float64)
    x_labels = [f"{v:.4g}" for v in x_ticks] if x_labels is None else list(x_labels)
    y_labels = [f"{v:.4g}" for v in y_ticks] if y_labels is None else list(y_labels)
    for entity, points, labels in [
        ("axis_x", np.stack([x_ticks, np.full(x_ticks.size, at_y)], -1), x_labels),
        ("axis_y", np.stack([np.full(y_ticks.size, at_x), y_ticks], -1), y_labels),
    ]:
        log_points(rec, entity, points, labels, frame=frame, color=REFERENCE_COLOR, radius=1.5)


def color_legend_box(
    x_range: tuple[float, float], y_range: tuple[float, float]
) -> tuple[tuple[float, float], tuple[float, float]]:
    """Where :func:`log_color_legend` goes for a heat map over ``x_range`` × ``y_range``: a bar
    right of it, 4 % of its width wide, over the middle 80 % of its height."""
    width, height = x_range[1] - x_range[0], y_range[1] - y_range[0]
    x0 = x_range[1] + 0.06 * width
    return (x0, x0 + 0.04 * width), (y_range[0] + 0.1 * height, y_range[1] - 0.1 * height)


def with_color_legend(x_range: tuple[float, float]) -> tuple[float, float]:
    """The x bounds of a view of a heat map over ``x_range`` and its :func:`color_legend_box`
    with its tick labels."""
    return x_range[0], x_range[1] + 0.3 * (x_range[1] - x_range[0])


def log_color_legend(
    rec: rr.RecordingStream,
    frame: str,
    value_range: tuple[float, float],
    x_range: tuple[float, float],
    y_range: tuple[float, float],
    title: str,
    *,
    colormap: str = "Viridis",
    samples: int = 64,
) -> None:
    """A colour bar: Rerun 0.41 draws none for a colour-mapped image, so one is drawn into the
    view as an image of its own.

    A ``samples``-high, one-wide ``DepthImage`` of values evenly spread over ``value_range``,
    colour-mapped as the heat map is (``colormap``, the same ``depth_range``), placed in the
    rectangle ``x_range`` × ``y_range`` (world coordinates of the y-up ``frame``) at
    ``<frame>/color_legend``, with its ends' values and round ticks between labelled right of it
    and the
    ``title`` (the metric) above it.
    """
    lo, hi = (float(v) for v in value_range)
    if not hi > lo:
        lo, hi = lo - 0.5, hi + 0.5
    x0, x1 = (float(v) for v in x_range)
    y0, y1 = (float(v) for v in y_range)
    ramp = np.linspace(lo, hi, samples, dtype=np.float32)[:, None]  # (samples, 1), row 0 low
    entity = f"{frame}/color_legend"
    log_y_up(rec, frame)
    rec.log(
        entity,
        rr.Transform3D(translation=[x0, y0, 0.0], scale=[x1 - x0, (y1 - y0) / samples, 1.0]),
        rr.DepthImage(
            ramp,
            meter=1.0,
            colormap=colormap,
            depth_range=(lo, hi),
            draw_order=DRAW_MARKERS - 1.0,
            magnification_filter="Nearest",
        ),
        static=True,
    )
    # The range's ends, and the round ticks inside it that are not crowding them.
    round_ticks = axis_ticks(lo, hi)
    step = float(round_ticks[1] - round_ticks[0]) if len(round_ticks) > 1 else hi - lo
    inner = round_ticks[(round_ticks > lo + 0.3 * step) & (round_ticks < hi - 0.3 * step)]
    ticks = np.concatenate([[lo], inner, [hi]])
    heights = y0 + (ticks - lo) / (hi - lo) * (y1 - y0)
    width = x1 - x0
    rec.log(
        f"{frame}/color_legend_ticks",
        rr.Points2D(
            np.stack([np.full(ticks.size, x1 + 0.6 * width), heights], -1),
            colors=REFERENCE_COLOR,
            radii=rr.Radius.ui_points(1.5),
            labels=[f"{v:.3g}" for v in ticks],
            show_labels=True,
            draw_order=DRAW_MARKERS,
        ),
        rr.LineStrips2D(
            [np.array([[x1, h], [x1 + 0.3 * width, h]]) for h in heights],
            colors=REFERENCE_COLOR,
            radii=rr.Radius.ui_points(0.75),
            draw_order=DRAW_MARKERS,
        ),
        static=True,
    )
    rec.log(
        f"{frame}/color_legend_title",
        rr.Points2D(
            [[0.5 * (x0 + x1), y1 + 0.04 * (y1 - y0)]],
            colors=REFERENCE_COLOR,
            radii=rr.Radius.ui_points(0.5),
            labels=[title],
            show_labels=True,
            draw_order=DRAW_MARKERS,
        ),
        static=True,
    )
