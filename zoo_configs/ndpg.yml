# RL Baselines3 Zoo hyperparameters of sb3-dpg's NDPG (sb3_dpg.NDPG), one entry per env id.
# Every constructor argument is spelled out. The learning rule is the same for every env -- the class's
# defaults: the trust-region step in action space, a critic refitted on the last 10 trials with centred
# rewards and a ridge that leaves the baseline's constant free, whose discount grows from 0.95 to gamma
# over the first 30 % of the run and which fits Q at the executed actions (critic_actions: executed),
# exploration annealed
# from σ = 0.4 to 0.1 over the first half but kept as wide as half the distance the critic sees to its
# maximum, and wider while the critic's quadratic model holds over the noise (behaviour_std: model_range);
# only the features and the budgets differ.
# The learning curve (the greedy discounted return) is the callback entry, as rl-zoo attaches callbacks.
# Train with:  sb3-dpg zoo train --algo ndpg --env <env id> -f logs

ToyMDP-v0:
  n_timesteps: 4000
  policy: LinearPolicy
  n_envs: 1
  step_rule: trust_region
  step_rule_kwargs: {}
  direction: natural
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: model_range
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
  critic_actions: executed
  critic_instruments: features
  behaviour_std_kwargs: null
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
  direction: natural
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: model_range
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
  critic_actions: executed
  critic_instruments: features
  behaviour_std_kwargs: null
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
  direction: natural
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: model_range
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
  critic_actions: executed
  critic_instruments: features
  behaviour_std_kwargs: null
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
  direction: natural
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: model_range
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
  critic_actions: executed
  critic_instruments: features
  behaviour_std_kwargs: null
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
  direction: natural
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: model_range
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
  critic_actions: executed
  critic_instruments: features
  behaviour_std_kwargs: null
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
  direction: natural
  n_episodes: 1
  n_steps: null
  gamma: 0.99
  behaviour_std: model_range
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
  critic_actions: executed
  critic_instruments: features
  behaviour_std_kwargs: null
  callback:
    - sb3_dpg.common.callbacks.GreedyEvalCallback:
        eval_freq: 10
        n_eval_episodes: 5
