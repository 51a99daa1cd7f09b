# FetchPush in the few-env-steps regime (docs/results/efficiency.md): TDAHER with RHER's relay
# (her.relay: the nets also learn to bring the gripper to the object, and exploration uses that
# half the time while the gripper is away from it), 2 workers x 1 episode per cycle (100 env steps)
# and 80 task + 80 reach updates of batch 256 per cycle: 1.6 updates per env step, RHER's ratio.
# An epoch is 50 cycles = 5,000 env steps with a test round of 50 episodes. Sustained 0.8 (the
# mean of a round and the two before it, 50 episodes each) at 30k, 25k, 45k, 40k and 30k env steps
# on seeds 0-4 (mean 34k; first 0.8 at 24k), each of those checkpoints 0.85-0.95 over 100 test
# episodes; 0.8 first crossed at 200k on each of 3 seeds for config/fetch_push.yaml (the paper's
# scale) and 100k / 105k / > 120k for this file without the relay (--set her.relay=false: 0.8
# updates per env step; 20-episode rounds). The learner does 2x the updates per env step of the
# paper-scale config, each 8x smaller.
task: FetchPush
seed: 0
train:
  epochs: 20
  cycles_per_epoch: 50
  n_actors: 2
  rollouts_per_actor: 1
  batches_per_cycle: 80
  batch_size: 256
  n_test_rollouts: 25  # x 2 workers: 50 test episodes per round (the sustained rule, efficiency.md)
  max_env_steps: 100000
ddpg:
  hidden: 256
  layers: 3
  actor_lr: 0.001
  critic_lr: 0.001
  polyak: 0.95
  # Target nets updated every 10 gradient steps (after mrl's target_network_update_freq 10), not
  # once per 40-step cycle as in baselines: the one change of the settings search that sped HER up
  # on Push (docs/results/her.md).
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
  relay: true
replay:
  capacity: 1000000
# Transformed data augmentation: on by default for Push, where it reached 0.8 test success at
# 373k env steps (mean of 3 seeds) against 440k, 480k and > 600k for the three HER seeds with the
# same settings, with target_update_every 0; with 10 (this file), 0.8 at 200k on each of 3 seeds
# against 320k, 400k and 400k for HER with the same learner (docs/results/tda.md).
# Plain HER: --set tda.enabled=false.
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
