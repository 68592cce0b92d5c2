- - actor_learning_rate
  - 0.001
- - batch_size
  - 128
- - buffer_size
  - 100000
- - env_kwargs
  - obs_coverage: true
    obs_time: true
    action_encoding: cartesian
    fairness_exponent: 2.0
    obs_served: false
    obs_others: probes
- - gamma
  - 0.99
- - gradient_steps
  - 1
- - learning_rate
  - 0.001
- - learning_starts
  - 2000
- - n_timesteps
  - 120000
- - noise_decay
  - 0.995
- - noise_decay_unit
  - episode
- - noise_min_sigma
  - 0.05
- - noise_sigma
  - 0.3
- - num_envs
  - 4
- - policy_delay
  - 2
- - policy_kwargs
  - net_arch:
      pi:
      - 256
      - 256
      qf:
      - 128
      - 128
    share_actor: true
    n_critics: 2
    critic_layer_norm: true
    waypoint_relative: true
    actor_agent_id: false
    waypoint_reach: 0.2
    action_encoding: cartesian
    num_agents: 3
- - preset
  - rl-any-m
- - prioritized
  - true
- - replay_buffer_kwargs
  - alpha: 0.6
    beta: 0.4
    epsilon: 0.001
    reward_scale: 0.01
    num_agents: 3
- - reward_centering
  - 0.001
- - target_noise_clip
  - 0.5
- - target_policy_noise
  - 0.2
- - tau
  - 0.01
- - train_freq
  - 1
