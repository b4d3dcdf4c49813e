"""
Experiment tooling: runs and sweeps (:mod:`~sb3_dpg.experiments.runner`,
:mod:`~sb3_dpg.experiments.sweep`), their statistics and plots (:mod:`~sb3_dpg.experiments.plotting`),
the thesis's configurations and figures (:mod:`~sb3_dpg.experiments.configurations`,
:mod:`~sb3_dpg.experiments.figures`), hyperparameter files, tuning and RL Baselines3 Zoo
(:mod:`~sb3_dpg.experiments.zoo`, :mod:`~sb3_dpg.experiments.tuning`,
:mod:`~sb3_dpg.experiments.rl_zoo3_plugin`), all behind the ``sb3-dpg`` command line
(:mod:`~sb3_dpg.experiments.cli`).
"""
