"""Experiment tooling: configurations, runs, sweeps, figures and the sb3-dpg command line."""
