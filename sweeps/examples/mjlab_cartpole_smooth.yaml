# mjlab's Cartpole balance task, one reward weight varied: the smooth-action reward at 1.0
# (the task's default) against 2.0. Runs on the CPU (pass --gpu-ids None and a TensorBoard
# logger, as below) or, with those two arguments removed, on a GPU. mjlab lives in its own
# venv (scripts/bootstrap.sh makes .venv-mjlab; mjlab pins mujoco 3.x), named here
# relative to this file:
#
#   ablate launch sweeps/examples/mjlab_cartpole_smooth.yaml --workers 2
#   ablate report mjlab_cartpole_smooth
#
# 5 seeds per arm (3 vs 3 can never reach alpha 0.05 two-sided; 5 vs 5 can).
name: mjlab_cartpole_smooth
description: mjlab Cartpole-Balance, smooth-action reward weight 1.0 vs 2.0, 5 seeds
base:
  trainer:
    kind: mjlab
    command: [../../.venv-mjlab/bin/train]
    task: Mjlab-Cartpole-Balance
    args: [--gpu-ids, None, --agent.logger, tensorboard]
  overrides:
    env.scene.num-envs: 256
    agent.num-steps-per-env: 24
    agent.max-iterations: 50
budgets:
  # one iteration of 2 envs x 8 steps: ends no episode, so no Train/mean_reward is logged
  smoke:
    env.scene.num-envs: 2
    agent.num-steps-per-env: 8
    agent.max-iterations: 1
vary:
  env.rewards.smooth-reward.weight: [1.0, 2.0]
seeds: 5
analysis:
  metrics: ["Loss/value:last"]
  baseline: 1.0
  alpha: 0.05
  alternative: two-sided
