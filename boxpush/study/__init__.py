"""The studies: the companion's experiments, sweeps of jobs, the multiverse of decisions and
the verdicts on the paper's claims.

`companion` (every experiment of the notebooks), `sweep` and `schedule` (running jobs, with
progress), `multiverse` and `confirmatory` (the studies over decisions and map families),
`maps` (the map families), `verdict`, `verdict_v2`, `verdict_tables` and `stats` (the claims
and their statistics), `why` and `mechanism` (why Team Q fails: the study and what trained
tables tried), `planner` (a planner baseline), `beyond` (the later learners at their defaults), `contest` and
`lenient` (the tuned learners' contest, the SQKF verdict, Lenient Q's diagnosis), `pretrained`
(the shipped tables of the confirmatory trainings), `executors` (local processes or a Dask
cluster) and `scaleout` (a rebuild's wall time on more workers, predicted).
"""
