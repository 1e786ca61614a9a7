"""Tables and markdown from stored results: the comparison (``tendon compare``) and ``report.md``.

Modules
-------
tables : the comparison tables as frames.
compare : their markdown and the files ``tendon compare`` writes.
report : ``results/report.md``, embedding the reproduction, the comparison and the figures.
"""
