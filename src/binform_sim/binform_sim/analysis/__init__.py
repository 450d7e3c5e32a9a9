"""Offline analysis of binform runs: the paper's figures (Sec. 6), a per-run report with the
paper's claims checked, and side-by-side comparison of several runs.

Importing this package does not import matplotlib; :mod:`.figures` does (Agg backend).
"""
