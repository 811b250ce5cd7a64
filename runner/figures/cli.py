"""``manip-plot <job dir | sweep dir>``: the figures of a job or a sweep, as files.

Every option is checked, and the directory read, before anything is drawn: a mistake is one
line on stderr naming the option or the directory and what is allowed, exit status 2, nothing
written. Each figure goes to ``<out>/<name>.<format>`` atomically; the paths written are
printed, one a line.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from manip.errors import ManipError
from runner.collector import release_garbage_collector
from runner.errors import EXIT_BAD_INPUT

if TYPE_CHECKING:
    from runner.figures.sweep import ClosedForm

PROG = "manip-plot"
#: Where the figures go unless ``--out`` says: inside the directory drawn.
FIGURES_DIR = "figures"


class _Parser(argparse.ArgumentParser):
    """argparse whose mistakes are one line (no usage block), exit status 2."""

    def error(self, message: str):  # type: ignore[override]
        print(f"{self.prog}: error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT)


def formats(text: str) -> tuple[str, ...]:
    """``--format png,pdf``: formats of :data:`runner.figures.style.FORMATS`."""
    from runner.figures.style import FORMATS

    chosen = tuple(dict.fromkeys(item.strip().lower() for item in text.split(",") if item.strip()))
    wrong = [item for item in chosen if item not in FORMATS]
    if not chosen or wrong:
        raise argparse.ArgumentTypeError(
            f"{', '.join(wrong) or repr(text)} is not a format; allowed: a comma-separated list "
            f"of {', '.join(FORMATS)}"
        )
    return chosen


def size(text: str) -> tuple[float, float]:
    """``--size W,H``: inches, both positive."""
    try:
        width, height = (float(item) for item in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: need W,H in inches, e.g. 6,4") from None
    if not (0 < width <= 100 and 0 < height <= 100):
        raise argparse.ArgumentTypeError(f"{text!r}: width and height must be in (0, 100] inches")
    return width, height


def dpi(text: str) -> float:
    """``--dpi``: dots per inch of the raster formats, 10 to 2400."""
    try:
        value = float(text)
    except ValueError:
        value = float("nan")
    if not 10 <= value <= 2400:
        raise argparse.ArgumentTypeError(f"{text!r}: need a number of dots per inch, 10 to 2400")
    return value


def rollouts(text: str) -> tuple[int | str, ...]:
    """``--rollouts 0,3`` or ``worst,best``: rollout numbers or those two words."""
    from runner.figures.tracking import ROLLOUT_WORDS

    chosen: list[int | str] = []
    for item in (part.strip() for part in text.split(",")):
        if item in ROLLOUT_WORDS:
            chosen.append(item)
        elif item.isdigit():
            chosen.append(int(item))
        else:
            raise argparse.ArgumentTypeError(
                f"{item!r} is not a rollout; allowed: rollout numbers (0, 1, …) and "
                f"{', '.join(ROLLOUT_WORDS)}, comma-separated"
            )
    return tuple(chosen)


def parser() -> argparse.ArgumentParser:
    parse = _Parser(
        prog=PROG,
        description="Draw the figures of a manip-run job or sweep directory (PNG, PDF, SVG) "
        "into <dir>/figures. Needs matplotlib: pip install 'manip-jacobians[figures]'.",
    )
    parse.add_argument("directory", type=Path, help="a job directory or a sweep directory")
    parse.add_argument(
        "--format", type=formats, default=("png", "pdf"), dest="formats",
        help="comma-separated formats: png, pdf, svg (default png,pdf)",
    )  # fmt: skip
    parse.add_argument("--size", type=size, help="W,H in inches (default: each figure's own)")
    parse.add_argument("--dpi", type=dpi, default=150.0, help="raster resolution (default 150)")
    parse.add_argument(
        "--rollouts", type=rollouts,
        help="tracking job: the rollouts to draw, e.g. 0,3 or worst,best (default: the worst, "
        "the best, then the first ones, 4 in all)",
    )  # fmt: skip
    parse.add_argument("--style", help="a matplotlib style sheet: a name or a file")
    parse.add_argument("--out", type=Path, help="where to write (default <dir>/figures)")
    return parse


@dataclass(frozen=True)
class Options:
    """What to draw and how; the command line's options."""

    formats: tuple[str, ...] = ("png", "pdf")
    size: tuple[float, float] | None = None
    dpi: float = 150.0
    rollouts: tuple[int | str, ...] | None = None
    style: str | None = None
    out: Path | None = None


def plot(
    directory: str | Path,
    options: Options = Options(),
    closed_forms: Sequence[ClosedForm] = (),
    prog: str = PROG,
) -> list[Path]:
    """Draw the figures of the job or sweep in ``directory``; returns the files written.

    ``closed_forms`` are a study's closed forms for a sweep's figures. Raises
    :class:`runner.figures.style.MissingMatplotlibError` without matplotlib and
    :class:`manip.errors.ManipError` for a directory that cannot be drawn or a bad option.
    """
    from runner.figures.style import pyplot

    pyplot(options.style, prog)  # matplotlib and the style sheet first: they decide everything
    from runner.figures import sweep, tracking, workspace
    from runner.figures.data import Sweep, TrackingJob, WorkspaceJob, open_directory
    from runner.figures.style import Output, save

    release_garbage_collector()  # held by manip-plot while it imported matplotlib, pandas, rerun
    drawable = open_directory(directory)
    if options.rollouts and not isinstance(drawable, TrackingJob):
        raise ManipError(f"--rollouts: {directory} is not a tracking job (it has no rollouts)")
    if isinstance(drawable, WorkspaceJob):
        drawn = workspace.figures(drawable, options.size)
        what = f"workspace job of arm {drawable.arm.name}"
    elif isinstance(drawable, TrackingJob):
        drawn = tracking.figures(drawable, options.rollouts, options.size)
        what = f"tracking job of arm {drawable.arm.name}"
    else:
        assert isinstance(drawable, Sweep)
        for line in drawable.failed:
            print(f"{prog}: {directory}: left out, failed: {line}", file=sys.stderr)
        drawn = sweep.figures(drawable, closed_forms, options.size)
        arms = ", ".join(dict.fromkeys(str(a) for a in drawable.jobs["arm"].dropna()))
        what = f"sweep of {len(drawable.jobs)} jobs, arm {arms}"
    output = Output(
        options.out or Path(directory) / FIGURES_DIR, options.formats, options.dpi, options.size
    )
    written = []
    for name in list(drawn):
        written += save(drawn.pop(name), name, output)
    print(
        f"{prog}: {directory}: {what}: {len(written)} files in {output.directory}", file=sys.stderr
    )
    return written


def main(argv: list[str] | None = None) -> None:
    """Console entry point of ``manip-plot``."""
    args = parser().parse_args(argv)
    options = Options(args.formats, args.size, args.dpi, args.rollouts, args.style, args.out)
    try:
        written = plot(args.directory, options)
    except ManipError as error:
        message = str(error)
        prefix = "" if message.startswith(f"{PROG}: ") else f"{PROG}: error: "
        print(prefix + message, file=sys.stderr)
        raise SystemExit(EXIT_BAD_INPUT) from None
    for path in written:
        print(path)
