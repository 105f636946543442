"""The studies: the companion's experiments, the pieces they run, and the runner of them.

A study is a declaration (`declaration.Study`) in its own module: `experiments` (the sweeps
behind Figs. 5-7, the sensitivity study, the n-robot study, notebook 09's learners),
`multiverse` and `confirmatory` (the studies over decisions and map families), `why` and
`mechanism` (why Team Q fails: the study and what trained tables tried), `contest` and
`lenient` (the tuned learners' contest, the SQKF verdict, Lenient Q's diagnosis);
`companion.STUDIES` lists them in the order `companion.run_all` runs them. Their pieces run
through `runner` (dependencies, retry) on `executors` (local processes or a Dask cluster),
with `sweep` (jobs that train and test) and `schedule` (costs, progress); `scaleout` predicts
a rebuild's wall time on more workers. Beside them: `maps` (drawing the map families),
`planner` (a planner baseline), `pretrained` (the shipped tables of the confirmatory
trainings), `examples` (the notebooks' small worked examples) and
`beyond` (the later learners' table). The verdicts on the results are `boxpush.judge`.
"""
