"""
Run RL Baselines3 Zoo (``rl_zoo3``) with the sb3-dpg algorithms.

rl_zoo3 has no plugin hook for algorithms: ``train.py`` and ``enjoy.py`` fix the choices of
``--algo`` from ``rl_zoo3.utils.ALGOS`` when they parse the command line, before the
``--gym-packages`` modules are imported. So ``python -m rl_zoo3.train --algo ndpg`` cannot work,
and this module is a thin entry point instead (``sb3-dpg zoo``, also ``sb3-dpg-zoo`` and
``python -m sb3_dpg.experiments.rl_zoo3_plugin``): it registers the eight algorithms (``dpg``,
``ndpg``, ``adpg``, ``andpg``, ``spg``, ``nspg``, ``aspg``, ``anspg``) in ``ALGOS``, their Optuna
samplers in ``HYPERPARAMS_SAMPLER`` and converters in ``HYPERPARAMS_CONVERTER``, points
``--conf-file`` at the shipped ``sb3_dpg/zoo_configs/<algo>.yml`` when none is given, and then runs
rl_zoo3's own script with the rest of the command line unchanged. Importing ``sb3_dpg`` registers
the thesis's environments, so ``--gym-packages`` is not needed either::

    # train (logs/<algo>/<env>_<n>/, with rl-zoo's EvalCallback, Monitor logs and config.yml)
    sb3-dpg zoo train --algo andpg --env GridWorldMDP-v0 -f logs --seed 0

    # tune with rl-zoo's Optuna loop; a journal file makes the study shareable by several workers
    sb3-dpg zoo train --algo andpg --env GridWorldMDP-v0 -f logs \\
        -optimize --n-trials 20 --n-timesteps 10000 --sampler tpe --pruner median \\
        --storage logs/andpg_grid.log --study-name andpg-grid --no-optim-plots

    # watch or evaluate a trained agent
    sb3-dpg zoo enjoy --algo andpg --env GridWorldMDP-v0 -f logs --no-render

rl_zoo3's plot scripts (``plot_train``, ``all_plots``, ``plot_from_file``) are passed to
``rl_zoo3.cli`` after registration; they need ``seaborn``, which rl_zoo3 does not install.
"""

from __future__ import annotations

import contextlib
import sys
import types
from collections.abc import Callable, Iterator, Sequence
from importlib import resources
from pathlib import Path
from typing import Any

from sb3_dpg import ALGORITHMS
from sb3_dpg.experiments.cli import ZOO_SCRIPTS
from sb3_dpg.experiments.tuning import convert_params, make_rl_zoo3_sampler
from sb3_dpg.experiments.zoo import config_file

#: The rl-zoo names of the algorithms (``--algo``), lower case as rl-zoo spells its own.
ZOO_ALGORITHMS: tuple[str, ...] = tuple(name.lower() for name in ALGORITHMS)

_CONF_FLAGS = ("-conf", "--conf-file")
_ALGO_FLAG = "--algo"


def register_algorithms() -> None:
    """
    Add the sb3-dpg algorithms to rl_zoo3's ``ALGOS``, ``HYPERPARAMS_SAMPLER`` and
    ``HYPERPARAMS_CONVERTER`` (in place: rl_zoo3's modules hold references to these dicts).
    Safe to call more than once.
    """
    from rl_zoo3.hyperparams_opt import HYPERPARAMS_CONVERTER, HYPERPARAMS_SAMPLER
    from rl_zoo3.utils import ALGOS

    for name, cls in ALGORITHMS.items():
        zoo_name = name.lower()
        ALGOS[zoo_name] = cls
        HYPERPARAMS_SAMPLER[zoo_name] = make_rl_zoo3_sampler(zoo_name)
        HYPERPARAMS_CONVERTER[zoo_name] = convert_params


def _option_value(argv: Sequence[str], flags: Sequence[str]) -> str | None:
    for index, arg in enumerate(argv):
        for flag in flags:
            if arg == flag and index + 1 < len(argv):
                return argv[index + 1]
            if arg.startswith(flag + "="):
                return arg.split("=", 1)[1]
    return None


@contextlib.contextmanager
def shipped_conf_file(algorithm: str) -> Iterator[Path]:
    """
    :param algorithm: an algorithm name in any case
    :return: a context giving a filesystem path to the shipped ``<algo>.yml`` (rl-zoo opens a path;
        ``as_file`` extracts it to a temporary file should the package live in a zip)
    """
    with resources.as_file(config_file(algorithm)) as path:
        yield path


def import_enjoy() -> Callable[[], None]:
    """
    :return: ``rl_zoo3.enjoy.enjoy``. rl_zoo3 2.9 imports ``requests`` for its Hugging Face download
        without declaring it; when it is missing, a stand-in ``rl_zoo3.load_from_hub`` is installed
        so that agents in a local ``-f`` folder can still be loaded (only the hub download, used
        for ``-f rl-trained-agents``, then fails, with the fix in its message)
    """
    try:
        from rl_zoo3.enjoy import enjoy
    except ModuleNotFoundError as error:
        if error.name != "requests":
            raise
        stand_in = types.ModuleType("rl_zoo3.load_from_hub")

        def download_from_hub(*args: Any, **kwargs: Any) -> None:
            raise ModuleNotFoundError("rl_zoo3's download from the Hugging Face hub needs `requests`: pip install requests")

        stand_in.download_from_hub = download_from_hub  # type: ignore[attr-defined]
        sys.modules["rl_zoo3.load_from_hub"] = stand_in
        from rl_zoo3.enjoy import enjoy
    return enjoy


def main(argv: Sequence[str] | None = None) -> None:
    """
    Register the algorithms and run an rl_zoo3 script.

    :param argv: ``[script, *rl_zoo3 arguments]`` (default ``sys.argv[1:]``), script being
        ``train``, ``enjoy`` or another ``rl_zoo3.cli`` script
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__)
        return
    script, arguments = argv[0], argv[1:]
    if script not in ZOO_SCRIPTS:
        raise SystemExit(f"Unknown rl_zoo3 script {script!r}: choose one of {', '.join(ZOO_SCRIPTS)}")
    register_algorithms()
    algorithm = _option_value(arguments, (_ALGO_FLAG,))
    with contextlib.ExitStack() as stack:
        if script == "train" and algorithm in ZOO_ALGORITHMS and _option_value(arguments, _CONF_FLAGS) is None:
            path = stack.enter_context(shipped_conf_file(algorithm))
            arguments += ["--conf-file", str(path)]
        saved_argv = sys.argv
        sys.argv = [f"rl_zoo3 {script}", *arguments]
        try:
            if script == "train":
                from rl_zoo3.train import train

                train()
            elif script == "enjoy":
                import_enjoy()()
            else:
                try:
                    from rl_zoo3.cli import main as rl_zoo3_main
                except ModuleNotFoundError as error:
                    if error.name != "seaborn":
                        raise
                    message = f"rl_zoo3's {script} needs seaborn, which rl_zoo3 does not install: pip install seaborn"
                    raise SystemExit(message) from error

                sys.argv = ["rl_zoo3", script, *arguments]
                rl_zoo3_main()
        finally:
            sys.argv = saved_argv


if __name__ == "__main__":
    main()
