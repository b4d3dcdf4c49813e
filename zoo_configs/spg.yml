# RL Baselines3 Zoo hyperparameters of sb3-dpg's SPG (sb3_dpg.SPG), one entry per env id.
# Every constructor argument is spelled out. The learning rule is the same for every env -- the class's
# defaults: the trust-region step in action space, data from the exploration DPG uses (behaviour_std:
# adaptive; σ_π follows it, samples unweighted), a critic refitted on the last 10 trials with centred
# rewards and a ridge that leaves the baseline's constant free; only the features and the budgets differ.
# The learning curve (the greedy discounted return) is the callback entry, as rl-zoo attaches callbacks.
# Train with:  sb3-dpg zoo train --algo spg --env <env id> -f logs

ToyMDP-v0:
  n_timesteps: 4000
  policy: LinearPolicy
  n_envs: 1
  step_rule: trust_region
  step_rule_kwargs: {}
  direction: vanilla
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: adaptive
  behaviour_std_kwargs: null
  policy_std: null  # follows the exploration's σ
  max_importance_weight: 10.0
  importance_weighting: false  # the critic fits the samples unweighted, as DPG's does
  critic_ridge: 0.03
  critic_forgetting: 0.0
  critic_recursive: false
  on_nonfinite: raise
  log_interval: 10
  stats_window_size: 100
  policy_kwargs: dict(features='rbf', features_kwargs=dict(n_centres=20), init_scale=0.0)
  critic_window: 10
  critic_reward_centering: true
  critic_ridge_intercept: false
  critic_gamma_start: 0.95
  critic_gamma_fraction: 0.3
  critic_actions: behaviour
  critic_instruments: features
  callback:
    - sb3_dpg.common.callbacks.GreedyEvalCallback:
        eval_freq: 1
        n_eval_episodes: 10

ToyMDPNoBlobs-v0:
  n_timesteps: 4000
  policy: LinearPolicy
  n_envs: 1
  step_rule: trust_region
  step_rule_kwargs: {}
  direction: vanilla
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: adaptive
  behaviour_std_kwargs: null
  policy_std: null  # follows the exploration's σ
  max_importance_weight: 10.0
  importance_weighting: false  # the critic fits the samples unweighted, as DPG's does
  critic_ridge: 0.03
  critic_forgetting: 0.0
  critic_recursive: false
  on_nonfinite: raise
  log_interval: 10
  stats_window_size: 100
  policy_kwargs: dict(features='rbf', features_kwargs=dict(n_centres=20), init_scale=0.0)
  critic_window: 10
  critic_reward_centering: true
  critic_ridge_intercept: false
  critic_gamma_start: 0.95
  critic_gamma_fraction: 0.3
  critic_actions: behaviour
  critic_instruments: features
  callback:
    - sb3_dpg.common.callbacks.GreedyEvalCallback:
        eval_freq: 1
        n_eval_episodes: 10

GridWorldMDP-v0:
  n_timesteps: 25000
  policy: LinearPolicy
  n_envs: 1
  step_rule: trust_region
  step_rule_kwargs: {}
  direction: vanilla
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: adaptive
  behaviour_std_kwargs: null
  policy_std: null  # follows the exploration's σ
  max_importance_weight: 10.0
  importance_weighting: false  # the critic fits the samples unweighted, as DPG's does
  critic_ridge: 0.03
  critic_forgetting: 0.0
  critic_recursive: false
  on_nonfinite: raise
  log_interval: 10
  stats_window_size: 100
  policy_kwargs: dict(features='rbf', features_kwargs=dict(n_centres=5), init_scale=0.0)
  critic_window: 10
  critic_reward_centering: true
  critic_ridge_intercept: false
  critic_gamma_start: 0.95
  critic_gamma_fraction: 0.3
  critic_actions: behaviour
  critic_instruments: features
  callback:
    - sb3_dpg.common.callbacks.GreedyEvalCallback:
        eval_freq: 1
        n_eval_episodes: 10

CartPoleMDP-v0:
  n_timesteps: 180000
  policy: LinearPolicy
  n_envs: 1
  step_rule: trust_region
  step_rule_kwargs: {}
  direction: vanilla
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: adaptive
  behaviour_std_kwargs: null
  policy_std: null  # follows the exploration's σ
  max_importance_weight: 10.0
  importance_weighting: false  # the critic fits the samples unweighted, as DPG's does
  critic_ridge: 0.03
  critic_forgetting: 0.0
  critic_recursive: false
  on_nonfinite: raise
  log_interval: 10
  stats_window_size: 100
  policy_kwargs: dict(features='rbf', features_kwargs=dict(n_centres=10), init_scale=0.0)
  critic_window: 10
  critic_reward_centering: true
  critic_ridge_intercept: false
  critic_gamma_start: 0.95
  critic_gamma_fraction: 0.3
  critic_actions: behaviour
  critic_instruments: features
  callback:
    - sb3_dpg.common.callbacks.GreedyEvalCallback:
        eval_freq: 1
        n_eval_episodes: 10

# The angle is read from (cos θ, sin θ): a 13 × 13 RBF grid over (θ, θ̇) with wrapped distance (the grid
# chosen on Pendulum-v1 itself, among 9 to 15 centres per dimension, with NDPG's defaults at 100k steps).
Pendulum-v1:
  n_timesteps: 100000
  policy: LinearPolicy
  n_envs: 1
  step_rule: trust_region
  step_rule_kwargs: {}
  direction: vanilla
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: adaptive
  behaviour_std_kwargs: null
  policy_std: null  # follows the exploration's σ
  max_importance_weight: 10.0
  importance_weighting: false  # the critic fits the samples unweighted, as DPG's does
  critic_ridge: 0.03
  critic_forgetting: 0.0
  critic_recursive: false
  on_nonfinite: raise
  log_interval: 10
  stats_window_size: 100
  policy_kwargs: dict(features='rbf', features_kwargs=dict(angle_pairs=[(0, 1)], n_centres=[13,
    13]), init_scale=0.0)
  critic_window: 10
  critic_reward_centering: true
  critic_ridge_intercept: false
  critic_gamma_start: 0.95
  critic_gamma_fraction: 0.3
  critic_actions: behaviour
  critic_instruments: features
  callback:
    - sb3_dpg.common.callbacks.GreedyEvalCallback:
        eval_freq: 10
        n_eval_episodes: 5

MountainCarContinuous-v0:
  n_timesteps: 50000
  policy: LinearPolicy
  n_envs: 1
  step_rule: trust_region
  step_rule_kwargs: {}
  direction: vanilla
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: adaptive
  behaviour_std_kwargs: null
  policy_std: 1.0
  max_importance_weight: 10.0
  importance_weighting: false  # the critic fits the samples unweighted, as DPG's does
  critic_ridge: 0.03
  critic_forgetting: 0.0
  critic_recursive: false
  on_nonfinite: raise
  log_interval: 10
  stats_window_size: 100
  policy_kwargs: dict(features='rbf', features_kwargs=dict(n_centres=5), init_scale=0.0)
  critic_window: 10
  critic_reward_centering: true
  critic_ridge_intercept: false
  critic_gamma_start: 0.95
  critic_gamma_fraction: 0.3
  critic_actions: behaviour
  critic_instruments: features
  callback:
    - sb3_dpg.common.callbacks.GreedyEvalCallback:
        eval_freq: 10
        n_eval_episodes: 5
