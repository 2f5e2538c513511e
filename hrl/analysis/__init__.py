"""Presentation: what the chapters compute from cached results, draw and print.

Per chapter (``ch1``-``ch4`` with their figures and tables, ``common`` for what several share,
``learners`` for the per-learner tables), the figures, the tables (one set of number
formatters), the statistics (``stats`` over ``ttests``, ``intervals`` and ``verdicts``), the
scorecard (a package), the lattice analysis (``lattice``, ``markov``), the appendices' maths,
the caches' provenance and the thesis's own numbers. Nothing that makes results imports this
package.
"""
