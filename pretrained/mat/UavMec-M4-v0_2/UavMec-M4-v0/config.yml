- - actor_learning_rate
  - 0.001
- - batch_size
  - 256
- - buffer_size
  - 100000
- - gamma
  - 0.95
- - gradient_steps
  - 1
- - learning_rate
  - 0.001
- - learning_starts
  - 2000
- - n_timesteps
  - 240000
- - noise_decay
  - 0.999
- - noise_decay_unit
  - step
- - noise_sigma
  - 0.5
- - num_envs
  - 4
- - policy_kwargs
  - n_critics: 1
    net_arch:
    - 256
    - 256
    num_agents: 4
- - preset
  - fast
- - prioritized
  - true
- - replay_buffer_kwargs
  - alpha: 0.6
    beta: 0.4
    epsilon: 0.001
    num_agents: 4
    reward_scale: 0.01
- - tau
  - 0.01
- - train_freq
  - 1
