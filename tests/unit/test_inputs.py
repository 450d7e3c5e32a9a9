"""The checks every lockstep input passes before it is used."""

from __future__ import annotations

import math

from binform_common.inputs import finite_problem, signs_problem


def test_signs_are_exactly_plus_or_minus_one() -> None:
    assert signs_problem((1.0, -1.0, 1.0)) is None
    assert "3.0 on axis 1" in signs_problem((3.0, 1.0))
    assert "0.0 on axis 2" in signs_problem((1.0, 0.0))
    assert "nan" in signs_problem((1.0, math.nan))


def test_commands_and_poses_are_finite() -> None:
    assert finite_problem((0.0, -2.5, 1e300)) is None
    assert "nan on axis 2" in finite_problem((1.0, math.nan))
    assert "inf on axis 1" in finite_problem((math.inf,))
