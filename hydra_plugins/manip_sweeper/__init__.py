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

Every launcher then composes each job once more (``load_sweep_config``, in the process that
runs the job). :class:`CachingConfigLoader`, which the sweeper hands to its launcher, does
the expensive part of that compose — the defaults tree and the merge of its configs — once per
distinct set of config-group choices, and the rest (value overrides, the ``hydra.overrides``
lists, ``override_dirname``) for every job, as Hydra does.
"""

# No `from __future__ import annotations`: Hydra imports plugin modules in a way that
# dataclasses cannot resolve string annotations in.

import copy
import os
import threading
import uuid
from collections import defaultdict
from collections.abc import Sequence
from dataclasses import dataclass, replace

from hydra._internal.config_loader_impl import ConfigLoaderImpl, get_overrides_dirname
from hydra._internal.config_repository import CachingConfigRepository
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra._internal.defaults_list import create_defaults_list
from hydra.conf import ConfigSourceInfo
from hydra.core.config_store import ConfigStore
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.core.override_parser.types import Override
from hydra.core.utils import JobRuntime
from hydra.errors import ConfigCompositionException
from hydra.types import HydraContext, RunMode, TaskFunction
from omegaconf import DictConfig, OmegaConf, open_dict
from omegaconf.errors import OmegaConfBaseException

#: Environment variable holding the number of jobs of the running sweep.
SWEEP_JOBS_VARIABLE = "MANIP_SWEEP_JOBS"


@dataclass
class FastSweeperConf:
    _target_: str = "hydra_plugins.manip_sweeper.FastSweeper"
    max_batch_size: int | None = None
    params: dict[str, str] | None = None


ConfigStore.instance().store(group="hydra/sweeper", name="fast", node=FastSweeperConf)


#: Compositions by sweep (a loader's id) and key, shared by the copies of one loader that a
#: worker process unpickles for each of its jobs. Hydra's plugin scan executes this module
#: again in the module's own namespace (once per job in a joblib worker), so an existing
#: cache is kept rather than replaced.
_COMPOSED: defaultdict[str, dict[tuple, tuple[DictConfig, dict]]] = globals().get(
    "_COMPOSED", defaultdict(dict)
)


class CachingConfigLoader(ConfigLoaderImpl):
    """Hydra's config loader, composing the defaults tree once per set of group choices.

    A job's config is ``compose(defaults tree of its group overrides) + its value
    overrides``. The first part is all of the cost (the defaults tree, reading and merging a
    dozen configs: ~100 ms) and depends only on the config name, the run mode and the group
    overrides (``arm=rr``, ``hydra/launcher=parallel``; Hydra's defaults lists interpolate
    group choices only, never config values), so it is cached by those and deep-copied for
    each job. The second part is :meth:`ConfigLoaderImpl._load_configuration_impl` of
    hydra-core 1.3.8 (pinned in pyproject.toml) line for line. ``tests/test_launchers.py``
    checks that the configs are those of Hydra's own loader.
    """

    def __init__(self, config_search_path) -> None:
        super().__init__(config_search_path)
        self._sweep = uuid.uuid4().hex
        self._composed: dict[tuple, tuple[DictConfig, dict]] = _COMPOSED[self._sweep]
        self._keeps_search_path: dict[tuple, bool] = {}
        self._base_sources = [source.path for source in self.repository.get_sources()]

    def __getstate__(self) -> dict:
        # Launchers pickle their context to the workers with every job (joblib) ...
        return {key: value for key, value in self.__dict__.items() if key != "_composed"}

    def __setstate__(self, state: dict) -> None:
        # ... so a worker finds the compositions of the jobs it ran before in its own
        # process-wide cache, by the sweep's id (loky keeps workers between jobs).
        self.__dict__.update(state)
        self._composed = _COMPOSED[self._sweep]

    def _parse_overrides_and_create_caching_repo(self, config_name, overrides):
        """Hydra's, without reading the primary config again once it is known not to extend
        the search path (17 ms a job).

        Hydra reads the primary config on every compose to find its ``hydra.searchpath``. The
        repository itself stays fresh per compose, as in Hydra: composing mutates the configs
        it caches.
        """
        parsed_overrides = OverridesParser.create().parse_overrides(overrides=overrides)
        repository = CachingConfigRepository(self.repository)
        searchpath_overrides = tuple(
            o.input_line for o in parsed_overrides if o.get_key_element() == "hydra.searchpath"
        )
        key = (config_name, searchpath_overrides)
        if self._keeps_search_path.get(key) is not True:
            self._process_config_searchpath(config_name, parsed_overrides, repository)
            sources = [source.path for source in repository.get_sources()]
            self._keeps_search_path[key] = sources == self._base_sources
        return parsed_overrides, repository

    def _load_configuration_impl(
        self,
        config_name,
        overrides,
        run_mode,
        from_shell: bool = True,
        validate_sweep_overrides: bool = True,
    ) -> DictConfig:
        from hydra import __version__, version

        self.ensure_main_config_source_available()
        parsed_overrides, caching_repo = self._parse_overrides_and_create_caching_repo(
            config_name, overrides
        )
        if validate_sweep_overrides:
            self.validate_sweep_overrides_legal(
                overrides=parsed_overrides, run_mode=run_mode, from_shell=from_shell
            )

        # Group overrides, as hydra.defaults_list.Overrides tells them from value overrides;
        # the defaults tree depends on them and on the search path (hydra.searchpath=...
        # changes where configs come from, and is also applied as a value).
        def is_group_override(override: Override) -> bool:
            return caching_repo.group_exists(override.key_or_group) and not isinstance(
                override.value(), dict
            )

        def shapes_the_tree(override: Override) -> bool:
            return is_group_override(override) or override.key_or_group.startswith(
                "hydra.searchpath"
            )

        key = (
            config_name,
            run_mode,
            tuple(o.input_line for o in parsed_overrides if shapes_the_tree(o)),
        )
        if key not in self._composed:
            defaults_list = create_defaults_list(
                repo=caching_repo,
                config_name=config_name,
                overrides_list=parsed_overrides,
                prepend_hydra=True,
                skip_missing=run_mode == RunMode.MULTIRUN,
            )
            composed = self._compose_config_from_defaults_list(
                defaults=defaults_list.defaults, repo=caching_repo
            )
            self._composed[key] = (composed, dict(defaults_list.overrides.known_choices))
        composed, known_choices = self._composed[key]
        cfg = copy.deepcopy(composed)
        config_overrides = [
            o for o in parsed_overrides if not o.is_sweep_override() and not is_group_override(o)
        ]

        OmegaConf.set_struct(cfg, True)
        OmegaConf.set_readonly(cfg.hydra, False)
        ConfigLoaderImpl._apply_overrides_to_config(config_overrides, cfg)
        app_overrides = []
        for override in parsed_overrides:
            if override.is_hydra_override():
                cfg.hydra.overrides.hydra.append(override.input_line)
            else:
                cfg.hydra.overrides.task.append(override.input_line)
                app_overrides.append(override)
        with open_dict(cfg.hydra):
            cfg.hydra.runtime.choices.update(known_choices)
            for env_key in cfg.hydra.job.env_copy:
                cfg.hydra.job.env_set[env_key] = os.environ[env_key]
        cfg.hydra.runtime.version = __version__
        cfg.hydra.runtime.version_base = version.getbase()
        cfg.hydra.runtime.cwd = os.getcwd()
        cfg.hydra.runtime.config_sources = [
            ConfigSourceInfo(path=x.path, schema=x.scheme(), provider=x.provider)
            for x in caching_repo.get_sources()
        ]
        if "name" not in cfg.hydra.job:
            cfg.hydra.job.name = JobRuntime().get("name")
        cfg.hydra.job.override_dirname = get_overrides_dirname(
            overrides=app_overrides,
            kv_sep=cfg.hydra.job.config.override_dirname.kv_sep,
            item_sep=cfg.hydra.job.config.override_dirname.item_sep,
            exclude_keys=cfg.hydra.job.config.override_dirname.exclude_keys,
        )
        cfg.hydra.job.config_name = config_name
        return cfg


def joblib_settings(launcher: DictConfig) -> dict | None:
    """The ``joblib.Parallel`` arguments hydra-joblib-launcher uses for ``launcher`` (the
    ``hydra.launcher`` node), or None for another launcher.

    Called with the same arguments, joblib reuses the launcher's loky workers, which stay
    alive between calls: a warm-up before the launch and the sweep table after it run there.
    """
    if not str(launcher.get("_target_", "")).endswith("JoblibLauncher"):
        return None
    from hydra_plugins.hydra_joblib_launcher._core import process_joblib_cfg

    settings = OmegaConf.to_container(launcher, resolve=True)
    assert isinstance(settings, dict)
    settings.pop("_target_", None)
    settings["backend"] = "loky"  # as the launcher sets it
    process_joblib_cfg(settings)
    return settings


def _warm_up_worker() -> None:
    # What every manip job imports first (pandas, rerun: a second of each worker's first job).
    import runner.jobs  # noqa: F401


class FastSweeper(BasicSweeper):
    """:class:`BasicSweeper` with a cheaper check of each batch and a caching config loader
    for its launcher (see the module docstring). With the joblib launcher, its workers are
    started and import manip's job code while this process checks the sweep."""

    def setup(
        self, *, hydra_context: HydraContext, task_function: TaskFunction, config: DictConfig
    ) -> None:
        loader = CachingConfigLoader(hydra_context.config_loader.get_search_path())
        super().setup(
            hydra_context=replace(hydra_context, config_loader=loader),
            task_function=task_function,
            config=config,
        )
        self._warm_up: threading.Thread | None = None
        settings = joblib_settings(config.hydra.launcher)
        if settings is not None:
            from joblib import Parallel, delayed, effective_n_jobs

            workers = effective_n_jobs(settings.get("n_jobs"))
            self._warm_up = threading.Thread(
                target=lambda: Parallel(**settings)(
                    delayed(_warm_up_worker)() for _ in range(workers)
                ),
                name="manip-warm-up",
                daemon=True,
            )
            self._warm_up.start()

    def validate_batch_is_legal(self, batch: Sequence[Sequence[str]]) -> None:
        try:
            self._validate(batch)
        finally:
            if getattr(self, "_warm_up", None) is not None:
                # The launch comes next (or the sweep ends): the workers must be done with the
                # warm-up, one Parallel at a time on loky's executor.
                self._warm_up.join()
                self._warm_up = None

    def _validate(self, batch: Sequence[Sequence[str]]) -> None:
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
        group_options: dict[str, list[str]] = {}
        for overrides in batch[1:]:
            for text in overrides:
                if text in checked:
                    continue
                checked.add(text)
                self._check_override(loader, parser, typed, text, group_options)

    @staticmethod
    def _check_override(loader, parser, typed, text: str, group_options: dict) -> None:
        (override,) = parser.parse_overrides([text])
        key = override.key_or_group
        if key.startswith("hydra") or override.is_add() or override.is_delete():
            return  # Hydra's own keys; additions are checked by the job (runner.build)
        if key not in group_options:  # one lookup per key (seed=0 … seed=99: one)
            group_options[key] = loader.get_group_options(key)
        options = group_options[key]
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
