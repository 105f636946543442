"""Judging: the verdicts on the paper's claims, from the test logs the studies compute.

`effects` (the effects both versions judge and the one improvement rule), `stats` (the
bootstrap intervals over seeds and over seeds x maps), `verdict` (version 1's rules, kept
unchanged so that its verdicts stay reproducible), `worlds` (version 1 over the multiverse's
grid: every world, robustness, the headline), `verdict_v2` (version 2's rules), `tables`
(version 2's co-primary table and dashboard), `secondary` (its pre-stated secondary
analyses and Bonferroni column) and `mechanism` (the mechanism study's registered rules).
Nothing here runs a study; the studies (`boxpush.study`) read their results through it.
"""
