# mjlab's G1 velocity task (flat terrain), one PPO coefficient varied: rsl_rl's learning
# rate at 1e-3 (the task's default) against 5e-4. The study to run on a GPU or a Ray cluster:
# drop `--gpu-ids None` (and the TensorBoard logger, if W&B is wanted) from args there. On a
# 2-core CPU the G1 steps at a few hundred env steps/s, so only the smoke budget runs here:
#
#   ablate launch sweeps/examples/mjlab_g1_velocity.yaml --budget smoke --seeds 2
#   ablate launch sweeps/examples/mjlab_g1_velocity.yaml --backend ray --address HEAD:6379
#
# 5 seeds per arm (3 vs 3 can never reach alpha 0.05 two-sided; 5 vs 5 can).
name: mjlab_g1_velocity
description: mjlab Velocity-Flat-Unitree-G1, PPO learning rate 1e-3 vs 5e-4, 5 seeds
base:
  trainer:
    kind: mjlab
    command: [../../.venv-mjlab/bin/train]
    task: Mjlab-Velocity-Flat-Unitree-G1
    args: [--gpu-ids, None, --agent.logger, tensorboard]
  overrides: {}
budgets:
  # one iteration of 2 envs x 8 steps: that the command, the overrides and the dumps work;
  # episodes of 0.1 s (5 policy steps) so that some end and rsl_rl logs Train/mean_reward
  smoke:
    env.scene.num-envs: 2
    agent.num-steps-per-env: 8
    agent.max-iterations: 1
    env.episode-length-s: 0.1
vary:
  agent.algorithm.learning-rate: [0.001, 0.0005]
seeds: 5
# as in mjlab_cartpole_entropy.yaml: rsl_rl's git state of a checkout that moves while the
# sweep runs is not the trainer's configuration
audit:
  ignore: [provenance.git]
analysis:
  # the mean episode return over rsl_rl's last 100 episodes, at the end of training
  metrics: ["Train/mean_reward:last"]
  baseline: 0.001
  alpha: 0.05
  alternative: two-sided
