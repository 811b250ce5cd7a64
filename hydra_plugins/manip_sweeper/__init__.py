"""``hydra/sweeper=fast``: a sweeper that checks a sweep before it starts at a fraction of
the cost. (It lives in the ``hydra_plugins`` namespace package because Hydra instantiates
sweepers only from there; Hydra imports it and registers its config on start-up.)

Hydra's basic sweeper composes every job twice: once to check the batch
(``validate_batch_is_legal``), once more in the launcher to run it. Composing costs about
110 ms (../shared notes), so for a sweep of many small jobs checking is a third of the time.

:class:`FastSweeper` keeps the check but does it cheaply. It composes the first job of each
batch in full, which catches everything the jobs share; every other distinct override
(``key=value`` seen in the batch) is then checked on its own: a group choice against the
group's options, a value against the typed node of the composed config (the schemas of
``runner.schema`` give every option of a group the same keys and types, so one composed
config types them all). A bad override still stops the sweep before any job runs, with
Hydra's own message; everything else — override syntax, launchers, output layout — is the
basic sweeper's.
"""

# No `from __future__ import annotations`: Hydra imports plugin modules in a way that
# dataclasses cannot resolve string annotations in.

import os
from collections.abc import Sequence
from dataclasses import dataclass

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.config_store import ConfigStore
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import ConfigCompositionException
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

#: Environment variable holding the number of jobs of the running sweep.
SWEEP_JOBS_VARIABLE = "MANIP_SWEEP_JOBS"


@dataclass
class FastSweeperConf:
    _target_: str = "hydra_plugins.manip_sweeper.FastSweeper"
    max_batch_size: int | None = None
    params: dict[str, str] | None = None


ConfigStore.instance().store(group="hydra/sweeper", name="fast", node=FastSweeperConf)


class FastSweeper(BasicSweeper):
    """:class:`BasicSweeper` with a cheaper check of each batch (see the module docstring)."""

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        if not batch:
            return
        # Tell the jobs how many there are ("job 3 of 40"): the environment reaches them
        # whichever launcher runs them.
        os.environ[SWEEP_JOBS_VARIABLE] = str(sum(len(b) for b in self.overrides or [batch]))
        loader = self.hydra_context.config_loader
        first = loader.load_sweep_config(master_config=self.config, sweep_overrides=list(batch[0]))
        typed = OmegaConf.masked_copy(first, [key for key in first if key != "hydra"])
        OmegaConf.set_readonly(typed, False)
        OmegaConf.set_struct(typed, True)
        parser = OverridesParser.create(config_loader=loader)
        checked = set(batch[0])
        for overrides in batch[1:]:
            for text in overrides:
                if text in checked:
                    continue
                checked.add(text)
                self._check_override(loader, parser, typed, text)

    @staticmethod
    def _check_override(loader, parser, typed, text: str) -> None:
        (override,) = parser.parse_overrides([text])
        key = override.key_or_group
        if key.startswith("hydra") or override.is_add() or override.is_delete():
            return  # Hydra's own keys; additions are checked by the job (runner.build)
        options = loader.get_group_options(key)
        if options:
            value = override.value()
            if value is not None and value not in options:
                raise ConfigCompositionException(
                    f"Could not find '{key}/{value}'\nAvailable options in '{key}':\n\t"
                    + "\n\t".join(sorted(options))
                )
            return
        try:
            OmegaConf.update(typed, key, override.value(), merge=True)
        except OmegaConfBaseException as error:
            raise ConfigCompositionException(f"Error merging override {text}") from error
