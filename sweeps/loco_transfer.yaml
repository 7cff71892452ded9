# A second study on critic_only's parent stage: is the locomotion branch better frozen (the
# paper's S7) or fine-tuned by the children? Per-branch critics, everything else as in
# critic_only.yaml (the same parent, budgets and seeds), so this sweep's frozen arm is the
# same record as critic_only's per_branch arm, seed for seed: a launch reuses those runs
# (or critic_only reuses these) instead of training them twice.
name: loco_transfer
description: only transfer[0].frozen swapped (frozen vs fine-tuned loco parent), per_branch critics, 3 seeds
base:
  robot:
    name: humanoid
  critic:
    topology: per_branch
parent:
  spec: parents/loco_humanoid.yaml
  branch: loco
  frozen: true
  budgets:
    smoke:
      budget.n_envs: 8
      budget.rollout_steps: 16
      budget.iterations: 3
      budget.checkpoint_every: 3
      ppo.minibatch_size: 64
      ppo.epochs: 2
    quick:
      # the parent spec's own budget (sweeps/parents/loco_humanoid.yaml: 128 envs x 60 its)
      budget.n_envs: 128
      budget.rollout_steps: 24
      budget.iterations: 60
      budget.checkpoint_every: 20
      ppo.minibatch_size: 768
      ppo.epochs: 5
vary:
  transfer[0].frozen: [true, false]   # the parent stage's transfer (parent.frozen above is overridden)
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
  # measured (see docs/training.md): ~5.5 min a run with two side by side on 2 cores,
  # 11 min with four; by iteration ~75 both topologies pass level 2, and both end at L4.
  # Same for both arms. Three choices beyond the sizes, each for a reason:
  # - rewards.scale_by_dt: per-step rewards x policy dt (as Isaac Lab does); unscaled returns
  #   (~2,500) cannot be fitted by a value-clipped critic in a few hundred iterations
  #   (explained variance stayed ~0 and the unified arm never left L0)
  # - curriculum: Table I's stand+reach levels L0-4 as given, L4 made terminal; the walking
  #   levels drop the pelvis support, which needs far more than 10 min to learn to carry
  # - evaluation.modes: standing only, since neither these levels nor the provisional
  #   parent's command any walking (the walking mode is evaluated where training covered it)
  quick:
    budget.n_envs: 64
    budget.rollout_steps: 24
    budget.iterations: 250
    budget.checkpoint_every: 50
    ppo.minibatch_size: 512
    ppo.epochs: 5
    rewards.scale_by_dt: true
    # the children train and are evaluated at the support the parent ends on and holds
    # (sweeps/parents/loco_humanoid.yaml)
    evaluation.modes: [standing]
    evaluation.support: 0.45
    curriculum.schedule: custom
    curriculum.levels:
      - {support: 0.45, min_steps: 20000}
      - {support: 0.45, target: {radius: [0.18, 0.305]}, pos_threshold: 0.1, success_rate: 0.32, min_steps: 20000}
      - {support: 0.45, target: {radius: [0.18, 0.33], mode: mixed}, pos_threshold: 0.08, success_rate: 0.34, min_steps: 20000}
      - {support: 0.45, target: {radius: [0.18, 0.355], mode: mixed}, pos_threshold: 0.07, success_rate: 0.36, min_steps: 20000}
      - {support: 0.45, target: {radius: [0.18, 0.38], mode: mixed}, pos_threshold: 0.06, success_rate: null, min_steps: 20000}
