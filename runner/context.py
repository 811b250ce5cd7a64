"""What the launcher knows about a job: where it writes and how it was asked for."""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class JobContext:
    """A job's output directory, its overrides and its number in the sweep."""

    output_dir: Path
    overrides: list[str] = field(default_factory=list)
    job_number: int = 0

    @property
    def name(self) -> str:
        return " ".join(self.overrides) if self.overrides else "defaults"
