"""Shared fixtures: paths and the paper's scenarios."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PAPER = ROOT / "config" / "paper"
PAPER_RUNS = ["a_leader_only", "b_case1_constant_disturbance", "c_case2_harmonic_tree",
              "d_sec5_observer"]


@pytest.fixture(scope="session")
def paper_dir() -> Path:
    return PAPER
