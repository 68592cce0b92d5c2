- - actor_learning_rate
  - 0.0001
- - batch_size
  - 256
- - buffer_size
  - 100000
- - demo_coef
  - 5.0
- - demo_loss
  - move
- - demonstrations
  - planner: ROLLOUT
    clean_episodes: 5
    noisy_episodes: 15
    noise: 0.05
    pretrain_steps: 3000
    pretrain_learning_rate: 0.001
    dagger_rounds: 8
    dagger_episodes: 10
    dagger_steps: 1500
    select_episodes: 2
    planner_kwargs:
      position_noise: 0.5
      fairness_weight: 3.0
      energy_weight: 4.0
      rings: 6
      directions: 36
- - gamma
  - 0.95
- - gradient_steps
  - 1
- - learning_rate
  - 0.001
- - learning_starts
  - 0
- - n_timesteps
  - 18000
- - noise_decay
  - 1.0
- - noise_decay_unit
  - step
- - noise_sigma
  - 0.1
- - num_envs
  - 4
- - policy_kwargs
  - net_arch:
    - 256
    - 256
    waypoint_reach: 0.2
    n_critics: 1
    num_agents: 3
- - preset
  - energy
- - prioritized
  - true
- - replay_buffer_kwargs
  - alpha: 0.6
    beta: 0.4
    epsilon: 0.001
    reward_scale: 0.01
    num_agents: 3
- - target_noise_clip
  - 0.5
- - target_policy_noise
  - 0.2
- - tau
  - 0.01
- - train_freq
  - 1
