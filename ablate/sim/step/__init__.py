"""The parts of one control step of ``LocoManipBatchEnv``, one job per module.

``actions`` (validate, clip and write the controls), ``forces`` (the support's wrench and the
pushes), ``physics`` (the batch's step and its divergence), ``terminations`` (falls, time
limits, the step's counts), ``resets`` (an env back at its nominal state, a new target),
``observe`` (the term inputs, the observations, the terminal infos); ``state`` (the record's
fixed numbers and the per-env episode arrays, the env's attributes) and ``levels`` (the task
level the batch runs at). Each part is functions over the env's arrays; the env
(``ablate.sim.batch_env``) holds the state and calls them in order.
"""
