# A G1 locomotion parent that walks forward unsupported (issue 11, attempt w29: w27, i.e. w22
# trained with pushes, with the swing foot's lift reward swing_lift 2.0 instead of 1.0;
# docs/training.md, "Walking the G1 unsupported"). The parent of critic_only_g1_walk.yaml,
# whose children reach while these legs walk (critic_only_g1.yaml stands on loco_g1.yaml).
#
# What it reaches, measured 2026-12-15 in the protocol's own evaluation (support 0, seed 42,
# 3,000 deterministic steps per mode, zero arm actions, never pushed), per step / averaged over
# 2-gait-cycle windows (evaluation.tracking_window_cycles), at seeds 1 / 2 / 3 of this spec:
# standing 0 / 0 / 0 falls, walking 0 / 0 / 0 falls; xy tracking error 0.208 / 0.253 / 0.216
# per step, over cycles 0.166 / 0.215 / 0.163 m/s (standing still at kp 300: 0.263 / 0.262, so
# 37%, 18% and 38% below): the first spec that walks at every seed tried. Its heading drifts:
# yaw rate error 0.40-0.45 per step, 0.147-0.174 over cycles (standing still 0.091), so it does
# not follow the protocol's small yaw commands (+-0.13 rad/s) and turns more than w27 did
# (0.090-0.126). Before it: w27 (swing_lift 1.0) held 0 falls at seeds 1-3 but walked at one
# seed clearly (0.183), one barely (0.233), one not (0.265); w28 (w27 with vx 2.0) the same,
# with other seeds (0.265 / 0.110 / 0.233). With swing_lift 2.0 the swing foot's lift kernel
# keeps rising to 0.62-0.69 at iteration 699 at every seed, where in the runs that stood it
# decayed to 0.09-0.10. Cost: 700 iterations of 256 envs x 24 steps, 4.3M env steps,
# 1,629-1,701 s of training with three trainings at once on the 2-core machine, eval ~10 s.
#
# Why it is built so (w15-w22): Unitree's own soft per-joint gains (unitree_rl_gym's G1: hips
# 100, knees 150, ankles 40; kd 2, knees 4), at which zero actions fall (15 per 1k steps), so
# the policy must learn to balance, which it does in ~1.5M env steps from a learned std of 0.8;
# unitree_rl_gym's reward set mapped onto our terms with its only-positive clamp; stepping
# needs w9's incentive (gait 1, swing_lift): without it every run stands still; vyaw 2.0
# keeps the heading (at 1.0 the run stood still; training on wider yaw commands, +-0.3 or
# +-0.5, tracked yaw better and walked worse); pushes (w27) keep the balance at every seed.
seed: 1
robot: {name: unitree_g1_23dof, mjcf: ../../ablate/robots/unitree_g1_23dof/g1_23dof_nomesh.xml}
control:
  kp: {loco: 100.0, arm: 40.0, held: 40.0}
  kd: {loco: 2.0, arm: 2.0, held: 2.0}
  kp_joints: {left_knee_joint: 150.0, right_knee_joint: 150.0,
              left_ankle_pitch_joint: 40.0, left_ankle_roll_joint: 40.0,
              right_ankle_pitch_joint: 40.0, right_ankle_roll_joint: 40.0}
  kd_joints: {left_knee_joint: 4.0, right_knee_joint: 4.0}
actions: {arm: {zeroed: true}}
task: {reward_kernels: {swing_height: 0.045}, push_interval_s: 5.0, push_velocity: 1.0}
rewards:
  scale_by_dt: true
  loco: {vx: 1.0, vy: 0.5, vyaw: 2.0, lin_vel_z: -2.0, ang_vel_xy: -0.05, orientation: 1.0,
         height: 1.0, action_rate: -0.01, alive: 0.15, gait: 1.0, swing_lift: 2.0, swing_height: -20.0,
         foot_slip: -0.2, hip_pos: -1.0}
actor: {std: {mode: scheduled, init: 0.8, final: 0.05}}
optimizer: {learning_rate: 3.0e-4}
budget: {n_envs: 256, rollout_steps: 24, iterations: 700, checkpoint_every: 50}
ppo: {minibatch_size: 1536, epochs: 5, target_kl: 0.02, timeouts: bootstrap, reward_clamp: [0.0, 1000.0], ent_coef: 0.01}
curriculum:
  schedule: custom
  levels:
    - {support: 0.0, success_rate: null, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}}
