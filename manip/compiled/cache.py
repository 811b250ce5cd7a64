"""Where compiled kernels are cached, and the one place numba is imported.

Kernels are compiled with ``cache=True``, so a process after the first loads machine code from
disk instead of compiling it again. numba writes its cache next to the source (``__pycache__``)
unless ``NUMBA_CACHE_DIR`` says otherwise; an installed package's folder is often not
writable, and numba also does not notice when a function that a cached kernel calls changes in
another module. So unless the user has set ``NUMBA_CACHE_DIR``, the cache is

    ``$XDG_CACHE_HOME/manip/numba/<digest>`` (``~/.cache/manip/numba/<digest>`` by default),

``<digest>`` being a hash of the kernels' sources and of the numba version: an edited kernel
module, or another numba, gets a fresh folder. Deleting the folder only costs one compilation.
"""

from __future__ import annotations

import hashlib
import os
import sys
from pathlib import Path
from types import ModuleType

#: The modules whose functions are compiled, in the order they import each other.
KERNEL_MODULES = ("plan", "layout", "chain", "linalg3", "pose", "laws", "engine", "selfmotion")
_PACKAGE = Path(__file__).resolve().parent


def cache_directory(numba_version: str) -> Path:
    """The documented cache folder of this version of the kernels' sources."""
    digest = hashlib.sha256(numba_version.encode())
    for name in KERNEL_MODULES:
        digest.update((_PACKAGE / f"{name}.py").read_bytes())
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "manip" / "numba" / digest.hexdigest()[:16]


def load_engine() -> ModuleType:
    """:mod:`manip.compiled.engine`, importing numba (once) with the cache folder set first."""
    _configure_numba()
    from manip.compiled import engine

    return engine


def load_selfmotion() -> ModuleType:
    """:mod:`manip.compiled.selfmotion` (the self-motion search's ascent), as
    :func:`load_engine`: in the same cache folder."""
    _configure_numba()
    from manip.compiled import selfmotion

    return selfmotion


def _configure_numba() -> None:
    import numba

    if not os.environ.get("NUMBA_CACHE_DIR"):
        directory = cache_directory(numba.__version__)
        # numba reads its cache folder when a function is decorated, i.e. when the kernel
        # modules are imported below; its config, not the environment, since numba is loaded.
        numba.config.CACHE_DIR = str(directory)
    _load_numba_registries()


def _load_numba_registries() -> None:
    """Import numba's NumPy implementations before the first kernel call does, without the
    probe for SciPy's BLAS they make at import: importing ``scipy.linalg`` for it is a large
    share of a cached kernel's start, and no kernel uses BLAS (the probe only chooses how
    numba's own ``np.correlate`` sums). numba's ``np.dot`` and ``np.linalg`` look for SciPy
    again when they are compiled, so nothing else in the process loses them."""
    blas = "scipy.linalg.cython_blas"
    if blas in sys.modules:  # SciPy is loaded already: the probe is free
        import numba.np.arraymath

        return
    sys.modules[blas] = None  # type: ignore[assignment]  # an ImportError, not SciPy loaded
    try:
        import numba.np.arraymath  # noqa: F401
    finally:
        del sys.modules[blas]


def thread_count() -> int:
    """The threads a run spreads its rollouts over: ``$NUMBA_NUM_THREADS`` if set, else one per
    core the process may use (numba's own default, without starting numba's thread pool)."""
    import numba

    return max(1, int(numba.config.NUMBA_NUM_THREADS))
