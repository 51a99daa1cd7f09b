# FetchSlide in the few-env-steps regime (docs/results/efficiency.md): TDAHER (R_target 0.7) with
# 2 workers x 1 episode per cycle (100 env steps) and 80 updates of batch 256 per cycle (0.8 updates
# per env step), target nets every 10 gradient steps; an epoch is 50 cycles = 5,000 env steps with
# a test round of 50 episodes. The relay (her.relay) is off: on Slide it did worse (seed 0).
# Short of 0.8 by 300k env steps on 3 seeds (20-episode rounds: 0.60, 0.45, 0.60 at 300k; best
# 0.65, 0.70, 0.70), against 0.0125-0.125 at 320k for the paper-scale config/fetch_slide.yaml.
task: FetchSlide
seed: 0
train:
  epochs: 60
  cycles_per_epoch: 50
  n_actors: 2
  rollouts_per_actor: 1
  batches_per_cycle: 80
  batch_size: 256
  n_test_rollouts: 25  # x 2 workers: 50 test episodes per round (the sustained rule, efficiency.md)
  max_env_steps: 300000
ddpg:
  hidden: 256
  layers: 3
  actor_lr: 0.001
  critic_lr: 0.001
  polyak: 0.95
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
# Transformed data augmentation with the paper's ranges and R_target 0.7 (the Slide TDAHER runs of
# docs/results/slide.md and efficiency.md).
tda:
  enabled: true
  schedule: reward
  metric: test_success
  r_target: 0.7
