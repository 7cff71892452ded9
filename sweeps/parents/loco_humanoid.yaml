# The humanoid's locomotion parent (issue 11): a run spec whose loco branch the critic study's
# children start from. Arm zeroed (its joints PD-held at nominal).
#
# The honest fallback of issue 11: gymnasium's humanoid has ball feet and no ankles, so it
# can only stand by balancing actively; no budget that fits this machine learned that
# (attempts hum-1..2 in docs/training.md). The support is faded by falls (level.advance_by:
# fall_rate) from 1.0 to 0.45, the lowest strength the trained policy holds (at 0.4 it falls
# 20 times per 3,000 protocol steps); the protocol evaluates at that support
# (evaluation.support 0.45), so children must evaluate there too. The full fade to 0 is the
# Ray path's (loco_humanoid_full_fade.yaml).
#
# What it reaches, measured (seed 1, `ablate eval`: support 0.45, seed 42, 3,000 steps per
# mode, zero arm actions): standing 0 falls, walking 0 falls; walking tracking error
# 0.324 m/s xy / 0.134 rad/s yaw against 0.300 / 0.095 of a standing-still policy (zero
# actions at 0.45): it covers the walking commands but does not follow them, so a child
# study should read walking falls, not tracking. Training falls 0 throughout (L3, 0.45, from
# iteration ~25). Cost: 184,320 env steps, 377 s on the shared 2-core machine (load ~14,
# ~500 env steps/s); eval 143 s there. (Before main's merge at 14c7a32: 0 / 0 falls,
# 0.320 / 0.146, 437 s.)
seed: 1
robot: {name: humanoid}
actions: {arm: {zeroed: true}}
rewards: {scale_by_dt: true}
task: {reward_kernels: {velocity_sigma: 0.1}}
actor: {std: {init: 0.3, final: 0.1}}
budget: {n_envs: 128, rollout_steps: 24, iterations: 60, checkpoint_every: 20}
ppo: {minibatch_size: 768, epochs: 5}
evaluation: {support: 0.45}
curriculum:
  schedule: custom
  fall_window: 20000
  levels:
    - {support: 1.0, commands: {vx: [0.0, 0.3], vy: [-0.05, 0.05], vyaw: [-0.1, 0.1]}, advance_by: fall_rate, max_fall_rate: 1.0, min_steps: 30000}
    - {support: 0.7, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, advance_by: fall_rate, max_fall_rate: 1.0, min_steps: 30000}
    - {support: 0.55, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, advance_by: fall_rate, max_fall_rate: 1.0, min_steps: 30000}
    - {support: 0.45, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, success_rate: null}
