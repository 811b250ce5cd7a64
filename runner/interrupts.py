"""Ctrl-C and SIGTERM, raised where the process is and remembered.

Both signals raise an interrupt (:class:`KeyboardInterrupt`, :class:`Terminated`) that unwinds
the job, removing its temporary files. A library can turn that interrupt into another
exception: OmegaConf, interrupted while it restores a flag, raises ``AttributeError`` from its
``finally``. The signals received are therefore remembered, and an exception raised after one
is the interrupt's doing (:func:`raise_if_interrupted`), not a failed job. And Python itself
drops an exception raised inside a ``__del__`` (it prints "Exception ignored in ..." and goes
on): a signal landing in a finaliser, such as rerun's ``RecordingStream.__del__``, is raised
again where the run next checks (:func:`raise_received`), so the run still stops.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable
from typing import Any

#: The exit statuses of a run stopped by SIGINT and SIGTERM (128 + the signal's number).
EXIT_INTERRUPTED = 128 + signal.SIGINT
EXIT_TERMINATED = 128 + signal.SIGTERM

#: The signals this run received, in order.
RECEIVED_SIGNALS: list[int] = []


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where the process is, as Ctrl-C raises :class:`KeyboardInterrupt`."""


def interrupt_for(signum: int) -> KeyboardInterrupt:
    """The interrupt that ``signum`` raises."""
    return Terminated() if signum == signal.SIGTERM else KeyboardInterrupt()


def _raise_interrupt(signum: int, frame: object) -> None:
    RECEIVED_SIGNALS.append(signum)
    raise interrupt_for(signum)


#: ``sys.unraisablehook`` before :func:`catch_interrupts` replaced it.
_UNRAISABLE_HOOK: list[Callable[[Any], object]] = []


def _unraisable(unraisable: Any) -> None:
    """An interrupt raised in a finaliser is raised again by :func:`raise_received`: not
    Python's "Exception ignored in" and its traceback as well. Anything else as before."""
    if isinstance(unraisable.exc_value, KeyboardInterrupt) and RECEIVED_SIGNALS:
        return
    (_UNRAISABLE_HOOK[-1] if _UNRAISABLE_HOOK else sys.__unraisablehook__)(unraisable)


def catch_interrupts() -> dict[int, object]:
    """Install the handlers for SIGINT and SIGTERM, forgetting earlier signals; return the
    handlers they replace (:func:`restore_handlers` puts them back)."""
    RECEIVED_SIGNALS.clear()
    _UNRAISABLE_HOOK.append(sys.unraisablehook)
    sys.unraisablehook = _unraisable
    return {
        signum: signal.signal(signum, _raise_interrupt)
        for signum in (signal.SIGINT, signal.SIGTERM)
    }


def restore_handlers(previous: dict[int, object]) -> None:
    """Put back the handlers :func:`catch_interrupts` replaced, and forget the signals: in the
    same process (a test, a notebook) a later error is nobody's interrupt."""
    for signum, handler in previous.items():
        signal.signal(signum, handler)  # type: ignore[arg-type]
    if _UNRAISABLE_HOOK:
        sys.unraisablehook = _UNRAISABLE_HOOK.pop()
    RECEIVED_SIGNALS.clear()


def raise_received() -> None:
    """Raise the first received signal's interrupt, if a signal arrived: one whose interrupt
    was swallowed (raised in a ``__del__``) stops the run here instead of being lost."""
    if RECEIVED_SIGNALS:
        raise interrupt_for(RECEIVED_SIGNALS[0])


def raise_if_interrupted(error: BaseException) -> None:
    """Raise the first received signal's interrupt from ``error``, if a signal arrived."""
    if RECEIVED_SIGNALS:
        raise interrupt_for(RECEIVED_SIGNALS[0]) from error
