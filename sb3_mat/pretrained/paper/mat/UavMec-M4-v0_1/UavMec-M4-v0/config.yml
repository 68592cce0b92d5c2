- - actor_learning_rate
  - 3.0e-05
- - batch_size
  - 256
- - buffer_size
  - 100000
- - gamma
  - 0.95
- - gradient_steps
  - 1
- - learning_rate
  - 0.0001
- - learning_starts
  - 256
- - n_timesteps
  - 240000
- - noise_decay
  - 0.9995
- - noise_decay_unit
  - step
- - noise_sigma
  - 1.0
- - num_envs
  - 1
- - policy_kwargs
  - net_arch:
    - 400
    - 300
    - 200
    - 200
    n_critics: 1
    num_agents: 4
- - preset
  - paper
- - prioritized
  - true
- - replay_buffer_kwargs
  - alpha: 0.6
    beta: 0.4
    epsilon: 0.001
    num_agents: 4
- - tau
  - 0.01
- - train_freq
  - 1
