# MAT's presets for the UAV scenario, as rl-zoo3 keeps its hyperparameters: one entry per preset, with a line of
# help (`sb3-mat presets` lists them), `num_envs` (env copies), `env_kwargs` (the scenario's view: MecConfig fields
# of what the agents see and learn from, never its physics), `waypoint` (waypoint actors), `demonstrations` (learn
# from a planner first) and MAT's keywords. What depends on the scenario (the waypoints' reach, the number of UE
# tokens) is derived from its MecConfig by `sb3_mat.uav.presets.derived`. How each was chosen: docs/experiments.md.

mat:
  help: "RL alone, the recipe for any scenario: waypoint actors over the nearest UEs, twin critics that see what each move covers, the episode's objective as the reward"
  num_envs: 4
  env_kwargs:
    obs_coverage: true            # UE counts and f^e weights around the UAV (docs/MODEL.md)
    obs_time: true                # t / T: the horizon is fixed
    action_encoding: cartesian    # the action is the move: no heading seam
    reward_horizon: episode       # each slot's reward is its gain in the episode's objective J
    fairness_exponent: 4.0        # J = f^u (f^e)^4 sigma^3, sigma the share of the UEs' local energy saved
    saving_exponent: 3.0          # chosen by `sb3-mat sweep` on layout_seed 1 (docs/experiments.md)
  waypoint: true                  # the actor names the point to fly to; reach d^max / L
  learning_rate: 1.0e-3
  actor_learning_rate: 1.0e-3
  buffer_size: 100000
  batch_size: 128
  tau: 0.01
  gamma: 0.99                     # the last slot weighs 0.83 of the first
  learning_starts: 2000
  gradient_steps: 2
  noise_sigma: 0.3                # the distance the perturbed actors' actions keep from the actor's
  noise_decay: 0.995              # per episode of each env copy
  noise_decay_unit: episode
  noise_min_sigma: 0.05
  parameter_noise: true           # explore with noise on the actors' weights (Plappert et al. 2018)
  prioritized: true
  replay_buffer_kwargs: {alpha: 0.6, beta: 0.4, epsilon: 1.0e-3, normalize_reward: true}
  policy_delay: 2                 # MATD3: twin critics, delayed actors, target smoothing
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  reward_centering: 1.0e-3        # the critics learn r - r_bar (Naik et al. 2024)
  policy_average: 1.0e-3          # deterministic predictions fly a running average of the actors' weights
  policy_kwargs:
    net_arch: {pi: [256, 256], qf: [128, 128]}
    share_actor: true
    n_critics: 2
    critic_layer_norm: true
    waypoint_relative: true       # the output shifts the own position in logit space: 0 hovers
    set_encoder: nearest_ues      # the actor reads the UE tokens through a DeepSets encoder
    critic_reach: nearest_ues     # the critics see what each move's end covers among them

mat-any:
  help: "mat for any UE layout and any number of UAVs: nothing in the view is per UE or per UAV but the nearest UEs"
  base: mat
  env_kwargs: {obs_served: false, obs_others: probes}
  policy_kwargs: {actor_agent_id: false}

fast:
  help: "mat with small networks and one gradient step: a smoke test of the whole pipeline in seconds, not a result"
  base: mat
  learning_starts: 200
  gradient_steps: 1
  policy_kwargs: {net_arch: {pi: [32, 32], qf: [32, 32]}}

paper:
  help: "the paper's Section IV and Table III: [400, 300, 200, 200] networks, lr 3e-5 / 1e-4, gamma 0.95, batch 256, PER, N(0, 1) noise x 0.9995 per step, one env"
  num_envs: 1
  learning_rate: 1.0e-4
  actor_learning_rate: 3.0e-5
  buffer_size: 100000
  batch_size: 256
  tau: 0.01
  gamma: 0.95
  learning_starts: 256
  noise_sigma: 1.0
  noise_decay: 0.9995
  noise_decay_unit: step
  prioritized: true
  replay_buffer_kwargs: {alpha: 0.6, beta: 0.4, epsilon: 1.0e-3}
  policy_kwargs: {net_arch: [400, 300, 200, 200]}

demo:
  help: "from ROLLOUT's demonstrations (cloning, DART, 8 DAgger rounds), then RL with a cloning term: the planner's level, not RL's"
  num_envs: 4
  waypoint: true
  learning_rate: 1.0e-3
  actor_learning_rate: 1.0e-4
  buffer_size: 100000
  batch_size: 256
  tau: 0.01
  gamma: 0.95
  learning_starts: 0              # the replay is full of demonstrations
  noise_sigma: 0.1
  prioritized: true
  replay_buffer_kwargs: {alpha: 0.6, beta: 0.4, epsilon: 1.0e-3, reward_scale: 0.01}
  target_policy_noise: 0.2
  target_noise_clip: 0.5
  demo_coef: 5.0                  # the cloning term's weight beside -Q / mean|Q| (TD3+BC's scale)
  demo_loss: move
  policy_kwargs: {net_arch: [256, 256]}
  demonstrations:
    planner: ROLLOUT
    planner_kwargs: {position_noise: 0.5}  # plans for the imitator's position errors
    clean_episodes: 5
    noisy_episodes: 15
    noise: 0.05
    pretrain_steps: 3000
    pretrain_learning_rate: 1.0e-3
    dagger_rounds: 8
    dagger_episodes: 10
    dagger_steps: 1500
    select_episodes: 2
