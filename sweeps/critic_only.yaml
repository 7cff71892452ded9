# The paper's prescribed single-variable ablation (Sec. IV-D): one curriculum, one action
# space, one reward set; only the critic swapped; three seeds. Everything not written
# here is the schema's default (the paper's values where it gives them); `ablate plan`
# shows how many fields are held constant, `ablate check` guards the lock beside this file.
name: critic_only
description: only critic.topology swapped (unified vs per_branch), all else held, 3 seeds
base:
  robot:
    name: humanoid
vary:
  critic.topology: [unified, per_branch]
seeds: 3
budgets:
  # a whole run in well under a minute on one core: for tests and CI
  smoke:
    budget.n_envs: 8
    budget.rollout_steps: 16
    budget.iterations: 3
    budget.checkpoint_every: 3
    ppo.minibatch_size: 64
    ppo.epochs: 2
  # placeholder until measured: the learning developer tunes this block and relocks
  quick:
    budget.n_envs: 64
    budget.rollout_steps: 24
    budget.iterations: 150
    ppo.minibatch_size: 512
