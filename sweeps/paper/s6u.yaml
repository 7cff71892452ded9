# S6u, the paper's "unified" run, as faithfully as the schema and the 23-DoF G1 allow
# (facts: ../shared/paper/NOTES.md). Everything that S6u did differently from S6s is
# marked "S6u:"; `ablate diff sweeps/paper/s6u.yaml sweeps/paper/s6s.yaml` refuses and
# lists them all. The MJCF comes from $ABLATE_G1_MJCF (robot.mjcf: null).
robot:
  name: unitree_g1_23dof
curriculum:
  schedule: paper_s6u_40          # S6u: 40 levels, reach / +orient / +gripper / +payload
critic:
  topology: unified               # S6u: one critic on the concatenated loco + arm obs
  reward_routing: summed          # S6u: the critic learns loco + arm reward summed
  network: {hidden: [256, 256], activation: elu}
actor:
  network: {hidden: [256, 256], activation: elu}
  std: {mode: scheduled, init: 0.5, final: 0.15}
actions:
  loco: {extra_unapplied: 0}
  arm: {extra_unapplied: 7}       # S6u: 5 arm + 7 finger outputs; the fingers never reached the robot
optimizer:
  name: adamw
  split: shared                   # S6u: one AdamW over everything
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
  ratio: joint                    # S6u: one ratio from the summed log-probs of both actors
  advantage_normalization: per_rollout   # one advantage, normalised once over the rollout
  reward_clamp: [-10.0, 50.0]     # S6u: the summed reward clamped
  timeouts: terminal
rewards:
  loco:
    vx: 3.0                       # S6u: forward-velocity weight 3.0 (S6s: 5.0)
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
    # S6u: an extra gripper term, gated on level 20+ (never reached); the paper gives no
    # weight, 1.0 here marks its presence
    gripper: 1.0
budget:
  n_envs: 2048
  iterations: 20000
  rollout_steps: 24
seed: null
