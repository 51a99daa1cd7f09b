# FetchSlide with the baselines HER settings (but for the target update interval, as in
# fetch_push.yaml and fetch_pick_and_place.yaml) at the paper's scale of 8 workers x 2 episodes per
# cycle and 50 cycles: an epoch is 800 episodes = 40,000 env steps. baselines averages the
# gradients of 8 MPI workers of batch 256, i.e. one step of batch 2048 per update.
task: FetchSlide
seed: 0
train:
  epochs: 50
  cycles_per_epoch: 50
  n_actors: 8
  rollouts_per_actor: 2
  batches_per_cycle: 40
  batch_size: 2048
  n_test_rollouts: 10
  max_env_steps: 1000000
ddpg:
  hidden: 256
  layers: 3
  actor_lr: 0.001
  critic_lr: 0.001
  polyak: 0.95
  # Target nets every 10 gradient steps (mrl's target_network_update_freq), not once per 40-step
  # cycle as in baselines: the change that sped Push and PickAndPlace up (docs/results/her.md).
  # The Slide rows to 760k in docs/results/slide.md were made with 0 (once per cycle).
  target_update_every: 10
  gamma: 0.98
  action_l2: 1.0
  clip_return: 50
explore:
  random_eps: 0.3
  noise_eps: 0.2
her:
  strategy: future
  replay_k: 4
replay:
  capacity: 1000000
# Transformed data augmentation with the paper's ranges, Algorithm 1 with R_target 0.7 (as in
# fetch_push.yaml). Plain HER: --set tda.enabled=false.
tda:
  enabled: true
  copies: 1
  translate: true
  translate_x: 0.05
  translate_y: 0.05
  translate_z: 0.0
  rotate: true
  rotate_max_deg: 15
  pivot_x: 1.3
  pivot_y: 0.75
  mirror: true
  mirror_y: 0.7441
  mirror_prob: 0.5
  schedule: reward
  metric: test_success
  r_target: 0.7
  r_threshold: 0.0
  n_steps: 10
