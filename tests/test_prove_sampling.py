"""The prover's random points: all of an identity's samples at once are the samples drawn one by one."""

from __future__ import annotations

import casadi as ca
import numpy as np
import pytest

from vdc_compose.prove import sampling
from vdc_compose.variant.schema import Hydraulics

FREE = [ca.SX.sym("lift.q"), ca.SX.sym("lift.dq", 2), ca.SX.sym("lift.mass"), ca.SX.sym("lift.p_a"),
        ca.SX.sym("lift.p_s"), ca.SX.sym("lift.adapt", 3), ca.SX.sym("lift.tau_r")]  # fmt: skip
PARAMS = {"mass": np.array([120.0])}


def one_by_one(sampler, seed, count):
    """``count`` calls of the sampler as one matrix (an input's elements as rows), and the generator after."""
    rng = np.random.default_rng(seed)
    samples = [sampler(rng) for _ in range(count)]
    return np.vstack([np.column_stack([np.ravel(s[i]) for s in samples]) for i in range(len(samples[0]))]), rng


@pytest.mark.parametrize("overrides", [
    {},
    {"tau_r": lambda rng, v: rng.uniform(-10, 10, 1), "mass": lambda rng, v: v["mass"] * 1e-3,
     "dq": lambda rng, v: v["q"] * np.array([1.0, 2.0])},
], ids=["drawn at once", "overrides drawing between the samples"])  # fmt: skip
@pytest.mark.parametrize("extreme", [False, True])
def test_the_sample_matrix_is_the_samples_drawn_one_by_one(overrides, extreme):
    sampler = sampling.sampler(FREE, PARAMS, (-0.5, 1.2), Hydraulics(), extreme, True, overrides)
    expected, after = one_by_one(sampler, 7, 50)
    rng = np.random.default_rng(7)
    matrix = sampler.matrix(rng, 50)
    assert matrix.shape == expected.shape and np.array_equal(matrix, expected)  # bit for bit
    assert rng.random() == after.random()  # and the generator left in the same state


def test_a_repeated_name_and_a_wrong_override_size():
    twice = sampling.sampler([ca.SX.sym("a.tau_r"), ca.SX.sym("b.tau_r")], {}, (-1, 1), Hydraulics())
    expected, _ = one_by_one(twice, 3, 20)
    assert np.array_equal(twice.matrix(np.random.default_rng(3), 20), expected)
    wrong = sampling.sampler(FREE, PARAMS, (-1, 1), Hydraulics(), overrides={"dq": lambda rng, v: np.zeros(3)})
    with pytest.raises(ValueError, match="override of dq: 3 values, 2 expected"):
        wrong.matrix(np.random.default_rng(3), 20)
