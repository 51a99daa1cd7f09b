# FetchSlide with the baselines HER settings at the paper's scale of 8 workers x 2 episodes per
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
