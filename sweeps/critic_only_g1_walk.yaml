# The G1 critic ablation staged on the walking parent (parents/loco_g1_walk.yaml: Unitree's
# soft per-joint gains, trained with pushes, walks unsupported): only critic.topology swapped,
# its children trained on the protocol's walking commands at every level and evaluated
# standing and walking, so the arm reaches while the frozen legs balance and walk: the
# paper's loco-manipulation setting. Everything else is critic_only_g1.yaml's quick budget
# (300 iterations of 64 envs x 24 steps, its five levels, evaluated at level 2's reach
# conditions); the children carry the parent's gains and loco reward set (the unified
# critic sums the reward the legs were trained on).
# Pilot (seeds 1-3, 2026-12-23, docs/training.md "The G1 study on the walking parent"):
# every run passes level 2 (iterations 41-59) and keeps its curriculum reach rate to the
# end (.14-.32 at iteration 299); validated standing per_branch 31 / 36 / 33%, unified 2 /
# 22 / 34%; protocol falls per 16 x 3,000 steps 0-6 standing, 1-10 walking; walking xy
# error over gait cycles 0.159-0.198 m/s (standing still 0.262). Launch 1,847 s (parent
# 1,355 s, then 6 runs two at a time, 135-174 s each), eval 160 s. From the pilot's
# per-seed sds (0.161 unified, 0.025 per_branch) `ablate plan --pilot` gives 23 seeds per
# arm for 80% power at a difference of 0.10. Seeds 1-3 are the pilot's: it set the seed
# count (the analysis below was written after it), not the hypothesis or its direction.
name: critic_only_g1_walk
description: G1, staged on the walking parent - only critic.topology swapped, looks at 10, 20 and 28 seeds
parent:
  spec: parents/loco_g1_walk.yaml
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
      # the parent spec's own budget (sweeps/parents/loco_g1_walk.yaml: 256 envs x 700 its)
      budget.n_envs: 256
      budget.rollout_steps: 24
      budget.iterations: 700
      budget.checkpoint_every: 50
      ppo.minibatch_size: 1536
      ppo.epochs: 5
base:
  # the parent's loco gains, Unitree's soft per-joint ones: its frozen branch acts through
  # them and balances on them (loco_g1_walk.yaml)
  control:
    kp: {loco: 100.0, arm: 40.0, held: 40.0}
    kd: {loco: 2.0, arm: 2.0, held: 2.0}
    kp_joints: {left_knee_joint: 150.0, right_knee_joint: 150.0,
                left_ankle_pitch_joint: 40.0, left_ankle_roll_joint: 40.0,
                right_ankle_pitch_joint: 40.0, right_ankle_roll_joint: 40.0}
    kd_joints: {left_knee_joint: 4.0, right_knee_joint: 4.0}
  # the parent's loco reward set: the unified critic sums the reward the legs were trained on
  task: {reward_kernels: {swing_height: 0.045}}
  rewards:
    loco: {vx: 1.0, vy: 0.5, vyaw: 2.0, lin_vel_z: -2.0, ang_vel_xy: -0.05, orientation: 1.0,
           height: 1.0, action_rate: -0.01, alive: 0.15, gait: 1.0, swing_lift: 2.0, swing_height: -20.0,
           foot_slip: -0.2, hip_pos: -1.0}
  robot:
    name: unitree_g1_23dof
    mjcf: ../ablate/robots/unitree_g1_23dof/g1_23dof_nomesh.xml
vary:
  critic.topology: [unified, per_branch]
# At most 28 seeds per arm, trained by looks (analysis.sequential below): the last look's.
seeds: 28
# Pre-registered after the 3-seed pilot and before any of seeds 4-23 ran (the sequential
# design before the study's sequential launch):
analysis:
  primary: [standing.validated_reach_rate]  # the paper's headline, as in the other studies
  alternative: two-sided
  alpha: 0.05
  smallest_effect: 0.10
  # Looks at 10, 20 and 28 seeds per arm, Pocock-type spending, chosen by the rule's
  # operating characteristics at the pilot's per-seed sds (0.161 unified, 0.025 per_branch;
  # what `ablate plan --pilot` simulates): type-I error 0.049 (0.043 at equal sds), power
  # 0.82 against the fixed design's 0.81 at 23 seeds, expected seeds per arm 19.8 at the
  # smallest effect, 10 at three times it; 27.5 under no effect, at most 28. Two Pocock
  # looks (10-23, 12-24, 13-26) lost power or, with sds this unequal, ran the permutation
  # test above alpha; O'Brien-Fleming-type spending (10-23, 10-18-26) holds both but expects
  # 21.5-22.1 seeds per arm at the smallest effect. A futility stop (p above 0.5 or 0.7)
  # cut the seeds under no effect but took the power below the fixed design's, so none.
  sequential:
    looks: [10, 20, 28]
    boundary: pocock
    futility: null
  secondary:
    - standing.mean_time_to_reach_steps
    - standing.validated_per_1k_steps
    - standing.timeout_rate
    - walking.validated_reach_rate
    - walking.mean_time_to_reach_steps
    - walking.validated_per_1k_steps
    - walking.timeout_rate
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
    evaluation.modes: [standing, walking]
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
      - {support: 0.0, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, success_rate: 0.25, min_steps: 20000}
      - {support: 0.0, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, target: {radius: [0.18, 0.305]}, pos_threshold: 0.1, success_rate: 0.25, min_steps: 20000}
      - {support: 0.0, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, target: {radius: [0.18, 0.33]}, pos_threshold: 0.08, success_rate: 0.28, min_steps: 20000}
      - {support: 0.0, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, target: {radius: [0.18, 0.355], mode: mixed}, pos_threshold: 0.07, success_rate: 0.30, min_steps: 20000}
      - {support: 0.0, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, target: {radius: [0.18, 0.38], mode: mixed}, pos_threshold: 0.06, success_rate: null, min_steps: 20000}
