"""The redundancy study: every method of resolving the 3-link arm's redundancy from the same
starts (``conf/experiment/redundancy/``, ``manip-run -m sweep=redundancy``), compared by the
tracking summaries (:mod:`studies.redundancy.analysis`) and figures
(:mod:`studies.redundancy.figures`); the page is ``docs/redundancy.md``."""
