"""rundir layer: what a run directory's files mean, below the launch, the evaluation and the report.

Whether a run is done and its files are its own (verify), eval.json bound to its run and
protocol (binding, protocol), the sweep's analysis journal (analysis_journal). The paths of
a run directory and its status file (``ablate.io.RunDir``, ``RunStatus``) sit lower, in
io: the spec layer writes records into run directories.
"""
