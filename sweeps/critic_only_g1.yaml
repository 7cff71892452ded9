# The staged critic study on the paper's robot, the Unitree G1 23-DoF (12 leg + 5 right-arm
# actions; waist and left arm held): stage 1 trains a locomotion parent once, stage 2 the
# critic ablation of critic_only.yaml (only critic.topology swapped, looks at 10 and 20
# seeds) on top of its frozen loco branch. The model is the mesh-free G1 that ships with
# ablate, named here (not left to $ABLATE_G1_MJCF), so every machine resolves, locks and
# checks the same model.
# The quick budget was chosen by measurement (docs/training.md, "The G1 study", attempts
# g1s-0..8): 300 iterations of 64 envs x 24 steps at the protocol's support 0, reach-rate
# thresholds 0.25 / 0.25 / 0.28 / 0.30 (critic_only's 0.30-0.36 held unified at L0-L1);
# the frozen legs act on their mean (sampling at their std 0.05 cost ~1 fall per
# iteration); timeouts bootstrapped; level 2 relative-only (targets half absolute from L3).
# Measured (g1s-8, seeds 1-3, one run at a time on the shared 2-core machine, load 5-9):
# every run passes level 2 (unified at it 258 / 138 / 78, per_branch 48 / 57 / 39);
# per_branch keeps a curriculum reach rate of .06-.24 to the end (L3 / L4 / L3); unified
# s3 loses its rate within ~40 iterations of L3, the first mixed level (s2 after ~50,
# s1 reaches L3 only at 275): on the summed reward the base sway the reaching arm causes
# costs the loco terms more than reaching earns. Launch 2,608 s (parent 178 s), eval 64 s,
# report 9 s. Evaluated at level 2's reach conditions (below): standing falls per_branch
# 0 / 1 / 0, unified 0 / 0 / 0; validated reach rate per_branch 5.3% / 5.0% / 10%, unified
# 0 / 0 / 0; difference 0.068, exact p = 0.1: not established (3 seeds: exploratory).
# A fixed design needs 17 seeds per arm. At 3 the smallest exact p is 0.1, so no outcome
# could reach alpha 0.05.
# A 4-seed pilot of this design (seeds 5-8, 16-env protocol, 2026-12-15) was not established
# (difference 0.112, exact p 0.086) with per-seed sds 0.134 (per_branch) / 0.037 (unified);
# from those, `ablate plan --pilot` gives power 0.17 at 4 seeds for a difference of 0.10 (the
# humanoid study's smallest effect of interest) and 17 seeds per arm for 80%.
# Measured as the fixed design of 17 seeds (g1s-10, one launch of all 17 seeds from an empty
# records dir, 2 workers, idle machine, 2026-12-15): launch 2,055 s, eval 305 s, report 7 s;
# per_branch 7.2% against unified 0.4% validated, difference 0.067, Welch [0.027, 0.108],
# permutation p 5.5e-05: established at 17 vs 17.
name: critic_only_g1
description: G1, staged - a locomotion parent, then only critic.topology swapped, looks at 10 and 20 seeds
parent:
  spec: parents/loco_g1.yaml
  branch: loco
  frozen: true
  # the frozen legs act on their mean while the arm trains: no sampling noise (at the
  # parent's final std 0.05 it cost ~1 fall per iteration), no log-prob ratio
  frozen_actions: mean
  budgets:
    smoke:
      budget.n_envs: 8
      budget.rollout_steps: 16
      budget.iterations: 3
      budget.checkpoint_every: 3
      ppo.minibatch_size: 64
      ppo.epochs: 2
    quick:
      # the parent spec's own budget (sweeps/parents/loco_g1.yaml: 64 envs x 60 its)
      budget.n_envs: 64
      budget.rollout_steps: 24
      budget.iterations: 60
      budget.checkpoint_every: 20
      ppo.minibatch_size: 512
      ppo.epochs: 5
base:
  # the parent's loco gains: its frozen branch acts through them (loco_g1.yaml)
  control: {kp: {loco: 300.0, arm: 40.0, held: 40.0}}
  robot:
    name: unitree_g1_23dof
    mjcf: ../ablate/robots/unitree_g1_23dof/g1_23dof_nomesh.xml
vary:
  critic.topology: [unified, per_branch]
# At most 20 seeds per arm, trained by looks (analysis.sequential below): the last look's.
seeds: 20
# Pre-registered before the study's sequential launch (part of the lock):
analysis:
  primary: [standing.validated_reach_rate]  # the paper's headline, as in critic_only.yaml
  alternative: two-sided
  alpha: 0.05
  smallest_effect: 0.10                     # the humanoid study's smallest effect of interest
  # Looks at 10 and 20 seeds per arm, Pocock-type spending, non-binding futility above p 0.5,
  # chosen by the rule's operating characteristics at the 4-seed pilot's per-seed sds
  # (0.037 unified, 0.134 per_branch; what `ablate plan --pilot` simulates): type-I error
  # 0.045 (0.038 at equal sds), power 0.81 against the fixed design's 0.80 at 17 seeds,
  # expected seeds per arm 14.9 at the smallest effect, 14.6 under no effect, 10 at three
  # times it; at most 20. With sds this unequal the permutation test runs above its level
  # (Welch's interval alone holds it): with Pocock-type spending every earlier first look
  # tried (8-17, 9-18, 6-12-18, 8-13-18, 7-14-20) either simulated a type-I error above
  # 0.05 or fell below the fixed design's power; O'Brien-Fleming-type spending at 9 and 18
  # keeps both but expects 16.6 seeds per arm at the smallest effect; 10-15-20 expects 14.4
  # there but 19.7 under no effect, at just the fixed design's power (0.803). The futility
  # stop saves 5 seeds per arm under no effect and keeps the power above 0.80.
  sequential:
    looks: [10, 20]
    boundary: pocock
    futility: 0.5
default_budget: quick
budgets:
  smoke:
    budget.n_envs: 8
    budget.rollout_steps: 16
    budget.iterations: 3
    budget.checkpoint_every: 3
    ppo.minibatch_size: 64
    ppo.epochs: 2
  quick:
    budget.n_envs: 64
    budget.rollout_steps: 24
    budget.iterations: 300
    budget.checkpoint_every: 100
    ppo.minibatch_size: 512
    ppo.epochs: 5
    rewards.scale_by_dt: true
    # a 20 s episode's time limit is not in the observation: bootstrapped, a timeout is no
    # drop in the return for the critics to explain (the unified critic's returns carry the
    # loco reward, ~10x the arm's)
    ppo.timeouts: bootstrap
    # the children train and are evaluated at the support the parent ends on and holds
    # (sweeps/parents/loco_g1.yaml)
    evaluation.modes: [standing]
    evaluation.support: 0.0
    # evaluated at level 2's reach conditions (0.08 m, targets 0.18-0.33 m from the
    # shoulder), not the paper's (0.06 m, 0.18-0.40 m), at which the children of this
    # budget almost never validate (g1s-3: 3 of 115 targets, all in one run; g1s-8: 2 of
    # 111); a budget choice of this study; the protocol's targets stay absolute
    evaluation.pos_threshold: 0.08
    # 16 envs x 3,000 steps per run (the paper's one env saw ~20 targets per run here, so a
    # run's rate moved 5 points per validated target: g1s-8 per_branch 1 / 1 / 2 validated)
    evaluation.n_envs: 16
    evaluation.target_radius: [0.18, 0.33]
    evaluation.min_target_distance: 0.18
    curriculum.schedule: custom
    curriculum.levels:
      - {support: 0.0, success_rate: 0.25, min_steps: 20000}
      - {support: 0.0, target: {radius: [0.18, 0.305]}, pos_threshold: 0.1, success_rate: 0.25, min_steps: 20000}
      - {support: 0.0, target: {radius: [0.18, 0.33]}, pos_threshold: 0.08, success_rate: 0.28, min_steps: 20000}
      - {support: 0.0, target: {radius: [0.18, 0.355], mode: mixed}, pos_threshold: 0.07, success_rate: 0.30, min_steps: 20000}
      - {support: 0.0, target: {radius: [0.18, 0.38], mode: mixed}, pos_threshold: 0.06, success_rate: null, min_steps: 20000}
