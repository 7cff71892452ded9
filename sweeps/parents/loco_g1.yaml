# The G1's locomotion parent (issue 11): a run spec whose loco branch the G1 study's children
# start from. Arm zeroed (its joints PD-held at nominal), no pelvis support at any point.
#
# What it reaches, measured (docs/training.md, "Locomotion parents"): in the protocol's own
# evaluation (`ablate eval`: support 0, seed 42, 3,000 steps per mode, zero arm actions)
# standing 0 falls, walking 0 falls; walking tracking error 0.271 m/s xy / 0.091 rad/s yaw
# against 0.263 / 0.091 of a standing-still policy (zero actions at the same gains): it
# stands unsupported, it does not walk. Cost on issue 12's physics (5 ms x 4 substeps,
# rotor armature; parent 3b7e9baa): 92,160 env steps, 55 s training on the shared 2-core
# machine (load ~5, ~1,700 env steps/s), eval 28 s. (Before issue 12, 2 ms x 10: 1 / 1
# falls, 0.272 / 0.233, 368 s.)
#
# Why it is built so:
# - control.kp.loco 300 (the preset's 100, x3): at 100 the G1 at its nominal pose tips forward
#   within 1.5 s even with zero actions (39 falls / 3,000 steps), and learning that balance
#   did not fit the budget (attempts g1-1..3); from ~300 the PD-held pose stands by itself
#   (zero actions: 0 falls in both protocol modes). Children must use the same gains.
# - actor.std 0.1 -> 0.05: exploration noise is what tips a stiff G1 over (random actions of
#   std 0.1 fall 10 times per 1k steps at kp 300); the paper's 0.5 -> 0.15 falls all the time.
# - no walking commands: walking did not come out of any budget that fits this machine
#   (tracking error stayed that of standing still); children evaluate standing only.
seed: 1
# the mesh-free G1 shipped with ablate, named (not left to $ABLATE_G1_MJCF), so the parent
# resolves to the same model as the children of critic_only_g1.yaml on every machine
robot: {name: unitree_g1_23dof, mjcf: ../../ablate/robots/unitree_g1_23dof/g1_23dof_nomesh.xml}
control: {kp: {loco: 300.0, arm: 40.0, held: 40.0}}
actions: {arm: {zeroed: true}}
rewards: {scale_by_dt: true}
actor: {std: {init: 0.1, final: 0.05}}
budget: {n_envs: 64, rollout_steps: 24, iterations: 60, checkpoint_every: 20}
ppo: {minibatch_size: 512, epochs: 5}
curriculum:
  schedule: custom
  levels:
    - {support: 0.0, success_rate: null}
