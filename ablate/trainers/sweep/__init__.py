"""A foreign sweep: a sweep file naming another trainer, planned, launched and audited.

docs/trainers/launch.md. One job per module:
- ``schema``: the sweep file (``base.trainer``) and its checks;
- ``commands``: the command line of one run per trainer kind, and where its dump lands;
- ``plan``: the paired-seed matrix as planned runs (Hydra's composed config asked of the
  app before any run), written all or nothing;
- ``launch``: a thread (or a Ray task) per run running the trainer's command, resume,
  reuse, the study record at the end;
- ``audit``: a run's dump against its plan and its paired arm;
- ``report``: what ``ablate report`` checks of a launched sweep first, and the adapters'
  determinism findings.
"""
