"""Presentation: what the chapters compute from cached results, draw and print (per chapter),
the statistics, the lattice analysis, the appendices' maths and the thesis's own numbers.

Nothing that makes results imports this package."""
