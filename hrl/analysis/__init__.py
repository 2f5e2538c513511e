"""Presentation: what the chapters compute from cached results, draw and print.

Per chapter (``ch1``-``ch4``, and ``common`` for what several share), the figures, the tables
(one set of number formatters), the statistics, the lattice analysis, the appendices' maths and
the thesis's own numbers. Nothing that makes results imports this package.
"""
