# RL Baselines3 Zoo hyperparameters of sb3-dpg's ANDPG (sb3_dpg.ANDPG), one entry per env id.
# Every constructor argument is spelled out: the algorithm's defaults unless a comment says otherwise.
# The learning curve (the greedy discounted return) is the callback entry, as rl-zoo attaches callbacks.
# Train with:  python -m sb3_dpg.experiments.rl_zoo3_plugin train --algo andpg --env <env id> -f logs
# (the plugin registers the algorithms in rl_zoo3 and passes this file as --conf-file).
# Budgets are environment steps: learning trials × episodes per trial × horizon.

# Thesis §3.2.1 / §3.4: 200 trials × 1 episode × H = 20 steps, 20 RBF centres; defaults tuned on Toy.
ToyMDP-v0:
  n_timesteps: 4000
  policy: 'LinearPolicy'
  n_envs: 1
  step_rule: adaptive
  step_rule_kwargs: {c: 0.05, form: linear, min_denominator: 1.0e-08, max_step_norm: 0.5}
  direction: natural
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: 0.4
  behaviour_std_kwargs: null
  critic_ridge: 0.03
  critic_forgetting: 0.9
  critic_window: 1
  critic_reward_centering: false
  critic_ridge_intercept: true
  critic_gamma_start: null
  critic_gamma_fraction: 0.3
  critic_actions: behaviour
  critic_instruments: features
  critic_recursive: false
  on_nonfinite: raise
  log_interval: 10
  stats_window_size: 100
  policy_kwargs: "dict(features='rbf', features_kwargs=dict(n_centres=20), init_scale=0.0)"
  callback:
    - sb3_dpg.common.callbacks.GreedyEvalCallback:
        eval_freq: 1
        n_eval_episodes: 10

# The Toy MDP without the local blobs: same protocol as ToyMDP-v0.
ToyMDPNoBlobs-v0:
  n_timesteps: 4000
  policy: 'LinearPolicy'
  n_envs: 1
  step_rule: adaptive
  step_rule_kwargs: {c: 0.05, form: linear, min_denominator: 1.0e-08, max_step_norm: 0.5}
  direction: natural
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: 0.4
  behaviour_std_kwargs: null
  critic_ridge: 0.03
  critic_forgetting: 0.9
  critic_window: 1
  critic_reward_centering: false
  critic_ridge_intercept: true
  critic_gamma_start: null
  critic_gamma_fraction: 0.3
  critic_actions: behaviour
  critic_instruments: features
  critic_recursive: false
  on_nonfinite: raise
  log_interval: 10
  stats_window_size: 100
  policy_kwargs: "dict(features='rbf', features_kwargs=dict(n_centres=20), init_scale=0.0)"
  callback:
    - sb3_dpg.common.callbacks.GreedyEvalCallback:
        eval_freq: 1
        n_eval_episodes: 10

# Thesis §3.2.2 / §3.4: 500 trials × 1 episode × H = 50 steps, 25 RBF centres (5 × 5).
GridWorldMDP-v0:
  n_timesteps: 25000
  policy: 'LinearPolicy'
  n_envs: 1
  step_rule: adaptive
  step_rule_kwargs: {c: 0.05, form: linear, min_denominator: 1.0e-08, max_step_norm: 0.5}
  direction: natural
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: 0.4
  behaviour_std_kwargs: null
  critic_ridge: 0.03
  critic_forgetting: 0.9
  critic_window: 1
  critic_reward_centering: false
  critic_ridge_intercept: true
  critic_gamma_start: null
  critic_gamma_fraction: 0.3
  critic_actions: behaviour
  critic_instruments: features
  critic_recursive: false
  on_nonfinite: raise
  log_interval: 10
  stats_window_size: 100
  policy_kwargs: "dict(features='rbf', features_kwargs=dict(n_centres=5), init_scale=0.0)"
  callback:
    - sb3_dpg.common.callbacks.GreedyEvalCallback:
        eval_freq: 1
        n_eval_episodes: 10

# Thesis §3.4: 1800 trials × 1 episode × H = 100 steps, 100 RBF centres (10 × 10 over (θ, θ̇)).
# The algorithm's defaults with 10 centres per dimension: untuned, ANDPG ends at 52.02 [51.63, 52.30]
# over 3 seeds (`sb3-dpg reproduce 4-24`, docs/RESULTS.md), the thesis's optimum of about 52.
CartPoleMDP-v0:
  n_timesteps: 180000
  policy: 'LinearPolicy'
  n_envs: 1
  step_rule: adaptive
  step_rule_kwargs: {c: 0.05, form: linear, min_denominator: 1.0e-08, max_step_norm: 0.5}
  direction: natural
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: 0.4
  behaviour_std_kwargs: null
  critic_ridge: 0.03
  critic_forgetting: 0.9
  critic_window: 1
  critic_reward_centering: false
  critic_ridge_intercept: true
  critic_gamma_start: null
  critic_gamma_fraction: 0.3
  critic_actions: behaviour
  critic_instruments: features
  critic_recursive: false
  on_nonfinite: raise
  log_interval: 10
  stats_window_size: 100
  policy_kwargs: "dict(features='rbf', features_kwargs=dict(n_centres=10), init_scale=0.0)"
  callback:
    - sb3_dpg.common.callbacks.GreedyEvalCallback:
        eval_freq: 1
        n_eval_episodes: 10

# Gymnasium's Pendulum-v1 (H = 200): 500 trials; 27 RBF centres (3 per dimension of (cos θ, sin θ, θ̇));
# evaluated every 10 trials on 5 episodes so that evaluation does not dominate the run.
# Not the default c = 0.05: Pendulum's rewards (down to -16 a step) make gᵀd large, so (c/√t) d/(gᵀd) hardly
# moves θ and the return does not improve (ANDPG: -1053 -> -1120 mean episode reward); with c = 0.5 it learns
# (ANDPG -1292 -> -354, ANSPG -1201 -> -329; the vanilla ADPG/ASPG only to about -950).
Pendulum-v1:
  n_timesteps: 100000
  policy: 'LinearPolicy'
  n_envs: 1
  step_rule: adaptive
  step_rule_kwargs: {c: 0.5, form: linear, min_denominator: 1.0e-08, max_step_norm: 0.5}
  direction: natural
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: 0.4
  behaviour_std_kwargs: null
  critic_ridge: 0.03
  critic_forgetting: 0.9
  critic_window: 1
  critic_reward_centering: false
  critic_ridge_intercept: true
  critic_gamma_start: null
  critic_gamma_fraction: 0.3
  critic_actions: behaviour
  critic_instruments: features
  critic_recursive: false
  on_nonfinite: raise
  log_interval: 10
  stats_window_size: 100
  policy_kwargs: "dict(features='rbf', features_kwargs=dict(n_centres=3), init_scale=0.0)"
  callback:
    - sb3_dpg.common.callbacks.GreedyEvalCallback:
        eval_freq: 10
        n_eval_episodes: 5

# Gymnasium's MountainCarContinuous-v0 (H = 999, shorter once the car reaches the flag): 50 trials while
# the car fails, more once it succeeds; 25 RBF centres (5 × 5); evaluated every 10 trials on 5 episodes.
# Exploration is the hard part: σ = 1.0 (half the action range) instead of the default, since the
# action penalty alone pulls the policy to a = 0 until an episode happens to reach the flag.
MountainCarContinuous-v0:
  n_timesteps: 50000
  policy: 'LinearPolicy'
  n_envs: 1
  step_rule: adaptive
  step_rule_kwargs: {c: 0.05, form: linear, min_denominator: 1.0e-08, max_step_norm: 0.5}
  direction: natural
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: 1.0
  behaviour_std_kwargs: null
  critic_ridge: 0.03
  critic_forgetting: 0.9
  critic_window: 1
  critic_reward_centering: false
  critic_ridge_intercept: true
  critic_gamma_start: null
  critic_gamma_fraction: 0.3
  critic_actions: behaviour
  critic_instruments: features
  critic_recursive: false
  on_nonfinite: raise
  log_interval: 10
  stats_window_size: 100
  policy_kwargs: "dict(features='rbf', features_kwargs=dict(n_centres=5), init_scale=0.0)"
  callback:
    - sb3_dpg.common.callbacks.GreedyEvalCallback:
        eval_freq: 10
        n_eval_episodes: 5
