"""``difnav tune``: search a rule base's numbers for a better one over worlds x seeds.

The search space (``space``: which values of the YAML are tuned, and within which bounds) and the
in-place editing of the YAML text (``yamledit``: the tuned file is the input file with only the
tuned values changed, comments and layout kept) are pure modules; the study that drives the
optimiser, its objective and the command line build on them.
"""
