# The humanoid's locomotion parent with the full support fade to 0: the Ray path (issue 11).
# NOT measured to stand: on this 2-core machine the fade stalls at 0.4 (training falls rise
# from 1 to 4.4 per 1k steps over 150k steps there, attempt hum-1 in docs/training.md), and
# the issue's first try (1.05M env steps, 0.6 -> 0.3 -> 0) learned no balance. Its budget is
# an estimate, sized to be what a worker of a Ray cluster runs in about an hour; the fade
# advances only on falls (<= 1 per 1k env steps over the last 20k), so a budget too short
# shows as a run that ends on a supported level, never as a robot that falls at 0.
seed: 1
robot: {name: humanoid}
actions: {arm: {zeroed: true}}
rewards: {scale_by_dt: true}
task: {reward_kernels: {velocity_sigma: 0.1}}
actor: {std: {init: 0.3, final: 0.1}}
budget: {n_envs: 1024, rollout_steps: 24, iterations: 800, checkpoint_every: 50}
ppo: {minibatch_size: 6144, epochs: 5}
curriculum:
  schedule: custom
  fall_window: 100000
  levels:
    - {support: 1.0, commands: {vx: [0.0, 0.3], vy: [-0.05, 0.05], vyaw: [-0.1, 0.1]}, advance_by: fall_rate, max_fall_rate: 1.0, min_steps: 200000}
    - {support: 0.7, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, advance_by: fall_rate, max_fall_rate: 1.0, min_steps: 200000}
    - {support: 0.55, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, advance_by: fall_rate, max_fall_rate: 1.0, min_steps: 200000}
    - {support: 0.45, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, advance_by: fall_rate, max_fall_rate: 1.0, min_steps: 200000}
    - {support: 0.4, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, advance_by: fall_rate, max_fall_rate: 1.0, min_steps: 200000}
    - {support: 0.35, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, advance_by: fall_rate, max_fall_rate: 1.0, min_steps: 200000}
    - {support: 0.3, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, advance_by: fall_rate, max_fall_rate: 1.0, min_steps: 200000}
    - {support: 0.2, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, advance_by: fall_rate, max_fall_rate: 1.0, min_steps: 200000}
    - {support: 0.1, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, advance_by: fall_rate, max_fall_rate: 1.0, min_steps: 200000}
    - {support: 0.0, commands: {vx: [0.0, 0.6], vy: [-0.07, 0.07], vyaw: [-0.13, 0.13]}, success_rate: null}
