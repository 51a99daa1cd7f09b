# FetchReach with the baselines HER settings for this task (n_cycles 10, one worker):
# an epoch is 10 cycles x 1 worker x 2 episodes = 20 episodes = 1,000 env steps.
task: FetchReach
seed: 0
train:
  epochs: 10
  cycles_per_epoch: 10
  n_actors: 1
  rollouts_per_actor: 2
  batches_per_cycle: 40
  batch_size: 256
  n_test_rollouts: 10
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
