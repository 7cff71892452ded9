# Isaac Lab's G1 velocity task (flat terrain), one PPO coefficient varied: rsl_rl's entropy
# coefficient at 0.008 (the task's default, G1RoughPPORunnerCfg) against 0.004. Isaac Lab
# needs Isaac Sim and a GPU. Copy this file into the root of an Isaac Lab checkout: the
# command's files are named relative to the sweep file (./isaaclab.sh -p runs the train
# script in Isaac Lab's Python); here, without them, `ablate plan` refuses it in one line.
#
#   ablate plan isaaclab_g1_velocity.yaml --budget smoke
#   ablate launch isaaclab_g1_velocity.yaml --backend ray --address HEAD:6379
#
# 5 seeds per arm (3 vs 3 can never reach alpha 0.05 two-sided; 5 vs 5 can).
name: isaaclab_g1_velocity
description: Isaac Lab Isaac-Velocity-Flat-G1-v0, PPO entropy coefficient 0.008 vs 0.004, 5 seeds
base:
  trainer:
    kind: isaaclab
    command: [./isaaclab.sh, -p, scripts/reinforcement_learning/rsl_rl/train.py]
    task: Isaac-Velocity-Flat-G1-v0
    args: [--logger, tensorboard]
  overrides: {}
budgets:
  # one iteration of 2 envs: that the command, the overrides and the dumps work
  smoke:
    env.scene.num_envs: 2
    agent.max_iterations: 1
vary:
  agent.algorithm.entropy_coef: [0.008, 0.004]
seeds: 5
# rsl_rl's git state of a checkout that moves while the sweep runs is not the trainer's
# configuration
audit:
  ignore: [provenance.git]
analysis:
  # the mean episode return over rsl_rl's last 100 episodes, at the end of training
  metrics: ["Train/mean_reward:last"]
  baseline: 0.008
  alpha: 0.05
  alternative: two-sided
