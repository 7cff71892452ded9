# S6s, the paper's "dual" run, as faithfully as the schema and the 23-DoF G1 allow
# (facts: ../shared/paper/NOTES.md). A run spec, not a sweep: `ablate diff` it against
# s6u.yaml to see every way the paper's two runs differed besides the critic.
# The MJCF comes from $ABLATE_G1_MJCF (robot.mjcf: null).
robot:
  name: unitree_g1_23dof          # 12 leg + 5 right-arm joints controlled; waist, left arm held
curriculum:
  schedule: paper_table1          # the 13 levels of Table I
critic:
  topology: per_branch            # loco critic on loco obs, arm critic on arm obs
  reward_routing: by_branch       # loco reward -> loco critic, arm reward -> arm critic
  network: {hidden: [256, 256], activation: elu}
actor:
  network: {hidden: [256, 256], activation: elu}
  std: {mode: scheduled, init: 0.5, final: 0.15}   # log-std overwritten each iteration
actions:
  loco: {extra_unapplied: 0}
  arm: {extra_unapplied: 0}       # 5 arm outputs, all applied
optimizer:
  name: adamw
  split: per_branch               # one AdamW per branch
  learning_rate: 3.0e-4
  weight_decay: 1.0e-5
  schedule: cosine
ppo:
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  value_clip: 0.2
  max_grad_norm: 0.5
  epochs: 5
  minibatch_size: 4096
  vf_coef: 0.5
  ent_coef: 0.01
  ratio: per_branch               # one ratio and one clip per actor
  advantage_normalization: per_rollout   # one advantage per branch, each normalised over the rollout
  reward_clamp: null
  timeouts: terminal              # timeouts treated as terminal (no bootstrap)
rewards:
  loco:
    vx: 5.0
    vy: 1.5
    vyaw: 1.5
    height: 3.0
    orientation: 4.0
    gait: 2.0
    com_stability: 2.5
    leg_posture: 2.5
    standing_still: 2.0
    foot_stability: 1.5
    action_rate: -0.03
    jerk: -0.02
    energy: -0.0005
    alive: 0.5
  arm:
    distance: 4.0
    reaching: 12.0
    final_push: 6.0
    smooth: 3.0
    palm_orient: 3.0
    action_rate: -0.05
    jerk: -0.03
    workspace_violation: -2.0
    alive: 0.3
budget:
  n_envs: 2048
  iterations: 20000
  rollout_steps: 24
seed: null                        # the paper's runs set none; such a spec cannot launch
