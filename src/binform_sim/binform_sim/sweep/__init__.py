"""The sweep room: one scenario run over a grid of values of its fields (``binform sweep``),
its points as tasks on a Dask cluster.

:mod:`.grid` (the ``--set`` axes checked against the scenario, the grid's points),
:mod:`.cluster` (a local Dask cluster, or a client of a scheduler), :mod:`.tasks` (what
travels to a worker and the stop it looks for), :mod:`.jobs` (one point run by the reference
engine in the worker, or by ``binform run`` as its child), :mod:`.schedule` (points run at
most ``jobs`` at a time, a row per finished point, Ctrl-C), :mod:`.state` (sweep.json, for
``--resume``), :mod:`.progress`, :mod:`.table` (sweep.csv, sweep.md, the fitted slopes and
the spread across seeds) and :mod:`.plots`. ROS-free: a distributed point is a
``binform run`` child process.
"""
