"""Input and output: atomic writes, file formats, the results cache, the table store and run
folders (the limits on what is read are `boxpush.safeio`'s, on the floor below everything).

`archives` (npz and JSON archives, the one atomic writer), `files` (tables, logs, checkpoints),
`runfolder` (the CLI's output folders), `cache` (the results cache and its keys), `tablestore`
(learned tables kept for the studies), `shipped` (the sparse format of the shipped tables).
"""
