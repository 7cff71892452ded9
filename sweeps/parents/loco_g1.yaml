# PROVISIONAL locomotion parent for the Unitree G1 23-DoF (issue 11): the stand-and-reach levels of
# critic_only's quick budget (Table I L0-4, pelvis support on), the arm held still
# (actions.arm.zeroed: its joints PD-held at nominal), the loco branch trained; the children
# take the loco branch. It is here so that the staged machinery and its
# tests are real; the researched parent (a curriculum that fades the support to 0 and covers
# the protocol's walking commands) replaces this file. Budgets come from the sweep's
# parent.budgets; without a budget this spec trains at the schema's full size.
robot:
  name: unitree_g1_23dof
  mjcf: ../../ablate/robots/unitree_g1_23dof/g1_23dof_nomesh.xml   # the mesh-free G1 shipped with ablate
seed: 1
actions:
  arm:
    zeroed: true
rewards:
  scale_by_dt: true
curriculum:
  schedule: custom
  levels:
    - {min_steps: 20000}
    - {target: {radius: [0.18, 0.305]}, pos_threshold: 0.1, success_rate: 0.32, min_steps: 20000}
    - {target: {radius: [0.18, 0.33], mode: mixed}, pos_threshold: 0.08, success_rate: 0.34, min_steps: 20000}
    - {target: {radius: [0.18, 0.355], mode: mixed}, pos_threshold: 0.07, success_rate: 0.36, min_steps: 20000}
    - {target: {radius: [0.18, 0.38], mode: mixed}, pos_threshold: 0.06, success_rate: null, min_steps: 20000}
