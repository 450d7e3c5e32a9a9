"""binform_sim: the world and the harness, one room per step of a run's data flow:

scenario (YAML in, what each node knows) -> plant (the simulated agents) -> run (reference
run, or the distributed run's nodes) -> bag (recording, reading back) -> analysis (metrics,
claims, figures, report), with tools (live graph, replay) and the ``binform`` command line
on top. Imports point down only (tests/unit/test_architecture.py)."""
