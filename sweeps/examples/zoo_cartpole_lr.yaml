# rl-zoo3's PPO on CartPole-v1, one hyperparameter varied: a constant learning rate of
# 3e-4 (SB3's default) against 1e-3 (the zoo's tuned start value, here constant). ablate
# plans the paired-seed matrix, runs `python -m rl_zoo3.train` for each run, audits each
# run's own dump (config.yml, args.yml, the model's parameters) against its plan and its
# paired arm, and reports the pre-registered comparison:
#
#   ablate launch sweeps/examples/zoo_cartpole_lr.yaml && ablate report zoo_cartpole_lr
#
# 5 seeds per arm: with one two-sided test at alpha 0.05, 3 vs 3 seeds can never reach
# alpha (the smallest exact p is 0.1); 5 vs 5 can (0.008), with room for a seed that
# does not separate.
name: zoo_cartpole_lr
description: rl-zoo3 PPO CartPole-v1, constant learning_rate 3e-4 vs 1e-3, 5 seeds
base:
  trainer:
    kind: rl_zoo3
    algo: ppo
    env: CartPole-v1
    args: [--num-threads, "1", --device, cpu, --verbose, "0", --eval-freq, "-1"]
  overrides:
    n_timesteps: 50000
budgets:
  smoke:
    n_timesteps: 512
vary:
  learning_rate: [0.0003, 0.001]
seeds: 5
analysis:
  # the mean training episode return over SB3's last 100 episodes, at the end of training
  metrics: ["rollout/ep_rew_mean:last"]
  baseline: 0.0003
  alpha: 0.05
  alternative: two-sided
