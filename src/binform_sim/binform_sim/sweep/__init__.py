"""The sweep room: one scenario run over a grid of values of its fields (``binform sweep``).

:mod:`.grid` (the ``--set`` axes checked against the scenario, the grid's points),
:mod:`.jobs` (one point run by the reference engine in a child process, or by ``binform run``),
:mod:`.schedule` (points run in parallel, a line per finished point), :mod:`.table`
(sweep.csv, sweep.md and the fitted slopes) and :mod:`.plots` (log-log band plots and the
communication trade-off). ROS-free: a distributed point is a ``binform run`` child process.
"""
