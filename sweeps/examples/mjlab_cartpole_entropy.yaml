# mjlab's Cartpole balance task, one PPO coefficient varied: rsl_rl's entropy bonus at 0.01
# (the task's default) against 0.005. Runs on the CPU (pass --gpu-ids None and a
# TensorBoard logger, as below) or, with those two arguments removed, on a GPU. mjlab lives
# in its own venv (scripts/bootstrap.sh makes .venv-mjlab; mjlab pins mujoco 3.x), named
# here relative to this file:
#
#   ablate launch sweeps/examples/mjlab_cartpole_entropy.yaml --workers 2
#   ablate report mjlab_cartpole_entropy
#
# 5 seeds per arm (3 vs 3 can never reach alpha 0.05 two-sided; 5 vs 5 can).
name: mjlab_cartpole_entropy
description: mjlab Cartpole-Balance, PPO entropy coefficient 0.01 vs 0.005, 5 seeds
base:
  trainer:
    kind: mjlab
    command: [../../.venv-mjlab/bin/train]
    task: Mjlab-Cartpole-Balance
    args: [--gpu-ids, None, --agent.logger, tensorboard]
  overrides:
    env.scene.num-envs: 256
    agent.num-steps-per-env: 24
    agent.max-iterations: 60
budgets:
  # one iteration of 2 envs x 8 steps; episodes of 0.2 s (4 steps) so that some end and
  # rsl_rl logs Train/mean_reward
  smoke:
    env.scene.num-envs: 2
    agent.num-steps-per-env: 8
    agent.max-iterations: 1
    env.episode-length-s: 0.2
vary:
  agent.algorithm.entropy-coef: [0.01, 0.005]
seeds: 5
# rsl_rl dumps the git state of the repository its code was imported from (git/*.diff).
# Where mjlab is installed inside a repository that moves while the sweep runs (its venv
# in a checkout being committed to), that commit differs between paired runs although the
# trainer's code does not: measured once, every run drifted on it. Declared here, before
# the runs, the pair audit leaves it out; the report lists it. Remove this where mjlab is
# installed from a release.
audit:
  ignore: [provenance.git]
analysis:
  # the mean episode return over rsl_rl's last 100 episodes, at the end of training
  metrics: ["Train/mean_reward:last"]
  baseline: 0.01
  alpha: 0.05
  alternative: two-sided
