import math

import numpy as np
import pytest

from binform_sim.scenario import arrays as values


def test_expressions_evaluate_like_python_math():
    assert values.scalar("-2 - sqrt(3)") == -2 - math.sqrt(3)
    assert values.scalar("pi/4") == math.pi / 4
    assert values.scalar(3) == 3.0


@pytest.mark.parametrize(
    "text", ["__import__('os')", "open('x')", "2 +", "sqrt(-1)", "1/0", "True"]
)
def test_anything_but_arithmetic_is_refused(text):
    with pytest.raises(ValueError):
        values.scalar(text)


def test_matrix_constructors():
    rot = [[0, 1], [-1, 0]]
    k = values.array({"kron": [{"eye": 2}, rot]})
    assert k.shape == (4, 4) and k[2, 3] == 1 and k[0, 2] == 0
    b = values.array({"block_diag": [rot, [[2.0]]]})
    assert b.shape == (3, 3) and b[2, 2] == 2 and b[0, 1] == 1
    assert np.array_equal(values.matrix(50, 2, 2), 50 * np.eye(2))
    assert np.array_equal(values.array({"scale": [2, {"eye": 2}]}), 2 * np.eye(2))


def test_shape_errors_say_what_was_expected():
    with pytest.raises(ValueError, match="expected a 2x2 matrix, got shape 2x3"):
        values.matrix([[1, 2, 3], [4, 5, 6]], 2, 2)
    with pytest.raises(ValueError, match="same length"):
        values.array([[1, 2], [3]])
    with pytest.raises(ValueError, match="unknown matrix constructor"):
        values.array({"eyes": 2})


@pytest.mark.parametrize(
    "spec",
    [
        {"eye": 3},
        {"zeros": 2},
        {"zeros": [4]},
        {"zeros": [2, 5]},
        {"scale": [2, {"eye": 2}]},
        {"kron": [{"eye": 2}, {"zeros": [1, 3]}]},
        {"kron": [{"kron": [{"eye": 2}, {"zeros": [3]}]}, {"scale": [0.5, {"eye": 2}]}]},
    ],
)
def test_a_planned_shape_is_the_shape_built(spec):
    """The shape a kron's factors are checked by before they are built (so that a product
    over the limit is refused at once) is the shape building them gives."""
    assert values._planned_2d(spec) == np.atleast_2d(values.array(spec)).shape


def test_a_kron_over_the_limit_is_refused_before_its_factors_are_built():
    with pytest.raises(ValueError, match="9000000x9000000 matrix has more than the limit"):
        values.array({"kron": [{"eye": 3000}, {"eye": 3000}]})
    assert values._planned_2d([[1, 2]]) is None  # a literal: only building it tells
