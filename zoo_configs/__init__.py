"""rl-zoo hyperparameter files for the sb3-dpg algorithms."""
