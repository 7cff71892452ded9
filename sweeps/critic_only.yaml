# The paper's prescribed single-variable ablation (Sec. IV-D): one curriculum, one action
# space, one reward set; only the critic swapped. Everything not written here is the
# schema's default (the paper's values where it gives them); `ablate plan` shows how many
# fields are held constant and what the design can show, `ablate check` guards the lock
# (configs and analysis) beside this file.
name: critic_only
description: only critic.topology swapped (unified vs per_branch), all else held, looks at 5 and 8 seeds
base:
  robot:
    name: humanoid
# Stage 1 (issue 11): a locomotion parent, trained once (and reused by every later launch,
# of this sweep or another naming the same parent); every run starts from its loco branch,
# frozen, so the benchmark measures reaching on a robot that stands by itself.
# `frozen: false` fine-tunes it instead (a sweep varying transfer[0].frozen is that study).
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
  critic.topology: [unified, per_branch]
# At most 8 seeds per arm, trained by looks (analysis.sequential below): the last look's.
seeds: 8
# Pre-registered before any run (part of the lock; `ablate launch` journals its hash):
analysis:
  # the paper's headline, the only confirmatory test (Holm over this family only)
  primary: [standing.validated_reach_rate]
  alternative: two-sided        # per_branch - unified, either sign
  alpha: 0.05
  # 10 points of validated reach rate: the smallest gap that would change which critic a
  # practitioner picks (the paper's own gap was 3.5x in efficiency)
  smallest_effect: 0.10
  # Per-seed sd of that rate. The last quick-budget study measured 0.02 (per_branch) and
  # 0.058 (unified) from 3 seeds each; 3-seed sds are rough and issue 11 moves the study onto
  # a trained locomotion parent, so the larger one, rounded up, is taken for both arms.
  noise_sd: 0.06
  # Looks at 5 and 8 seeds per arm, Pocock-type spending, non-binding futility above p 0.5,
  # chosen by the rule's operating characteristics (`ablate plan`: seeded simulation at the
  # difference and sd above): type-I error 0.045, power 0.82 against the fixed design's
  # 0.81 at 7 seeds, expected seeds per arm 6.4 at the smallest effect and 6.4 under no
  # effect (at most 8), 5.0 at three times the smallest effect (this study has measured
  # larger ones). A look at 3 could never stop (the exact permutation p is never below 0.1
  # there), at 4 Pocock's level (0.031) is just above the smallest p (0.029), so the power
  # falls to 0.80; at 5 a clear difference stops the study. Pocock spends more at 5 of 8
  # (level 0.037) than O'Brien-Fleming-type spending (0.013, power 0.87 but 7.3 seeds per
  # arm expected at the smallest effect). The futility stop at 0.5 leaves the power as it
  # is and saves 1.5 seeds per arm under no effect; at 0.3 the power would fall below the
  # fixed design's.
  sequential:
    looks: [5, 8]
    boundary: pocock
    futility: 0.5
  # reported with their statistics, labelled exploratory, never given a verdict
  secondary:
    - standing.mean_time_to_reach_steps
    - standing.validated_per_1k_steps
    - standing.timeout_rate
    - walking.validated_reach_rate
    - walking.mean_time_to_reach_steps
    - walking.validated_per_1k_steps
    - walking.timeout_rate
# what `ablate plan` / `ablate launch` use without --budget: the one the README runs
# (`--budget none` plans the schema's, i.e. the paper's, budget: weeks on 2 cores)
default_budget: quick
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
