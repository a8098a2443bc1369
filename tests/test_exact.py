"""The exact decision of an identity (vdc_compose/exact.py) on small residuals whose truth is known."""

from __future__ import annotations

import random

import casadi as ca
import numpy as np
import pytest

from vdc_compose import exact

x, y, z = ca.SX.sym("x"), ca.SX.sym("y"), ca.SX.sym("z")


def residual(expression, inputs=(x, y, z)) -> ca.Function:
    return ca.Function("r", list(inputs), [expression, ca.DM.ones(expression.shape)])


def samples(n=20, seed=1, size=3):
    rng = np.random.default_rng(seed)
    return [[np.array([v]) for v in rng.uniform(-2, 2, size)] for _ in range(n)]


def test_polynomial_identity_holds_with_the_degree_from_the_graph():
    verdict = exact.decide(residual((x + y) ** 2 * z - (x * x + 2 * x * y + y * y) * z), samples(), seed=1)
    assert verdict.kind == "randomized" and verdict.log2_bound < -100
    assert verdict.degree == 3  # (x + y)^2 z: degree 3 propagated through add, sq and mul


def test_rational_degree_counts_numerator_and_denominator():
    # x/(y+1) + z: numerator x + z (y + 1) of degree 2 in the propagated representation
    verdict = exact.decide(residual(x / (y + 1) + z - (x + z * (y + 1)) / (y + 1)), samples(), seed=2)
    assert verdict.kind == "randomized" and verdict.degree == 3


def test_false_polynomial_identity_is_refuted_by_an_exact_nonzero():
    verdict = exact.decide(residual((x + y) ** 2 - (x * x + y * y)), samples(), seed=3)
    assert verdict.kind == "refuted" and "nonzero over Q" in verdict.witness


def test_a_residual_of_1e_minus_12_relative_is_refuted():
    verdict = exact.decide(residual(x * y * (1 + 1e-12) - y * x), samples(), seed=4)
    assert verdict.kind == "refuted"


def test_pythagoras_through_the_tangent_half_angle():
    # (CasADi itself simplifies sin(x)^2 + cos(x)^2 - 1 to 0; this form it keeps)
    verdict = exact.decide(residual(ca.sin(x) * ca.sin(x) * y + ca.cos(x) * ca.cos(x) * y - y), samples(), seed=5)
    assert verdict.kind == "randomized" and "sin/cos (tangent half-angle)" in verdict.substitutions


def test_a_rotation_applied_twice_is_the_double_angle():
    # copies of sin(x) built separately share one t (arguments compared structurally)
    lhs = 2 * ca.sin(x) * ca.cos(x) * y
    rhs = y * (2 * ca.cos(x) * ca.sin(x))
    assert exact.decide(residual(lhs - rhs), samples(), seed=6).holds


def test_sin_of_an_angle_used_directly_is_not_refuted_falsely():
    # sin(x) - x is false, but decoupling x from t cannot show it: no exact refutation claimed
    verdict = exact.decide(residual((ca.sin(x) - x) * y), samples(), seed=7)
    assert verdict.kind == "undecided"
    # with the angle used only through sin and cos, a nonzero is a counterexample
    assert exact.decide(residual((ca.cos(x) - 1) * y), samples(), seed=7).kind == "refuted"


def test_sqrt_is_a_free_variable_and_its_square_is_not_assumed():
    assert exact.decide(residual(ca.sqrt(x) * y - y * ca.sqrt(x)), samples(), seed=8).holds
    a = x * x + 1
    verdict = exact.decide(residual(ca.sqrt(a) * y * ca.sqrt(a) - a * y), samples(), seed=9)
    assert verdict.kind == "undecided" and "sqrt" in verdict.reason


def test_clamp_keeps_within_bounds_on_every_branch_the_samples_reach():
    lower, upper = ca.SX.sym("lower"), ca.SX.sym("upper")
    clamped = ca.if_else(x < lower, lower, ca.if_else(x > upper, upper, x))
    inside = ca.fmax(lower - clamped, 0) + ca.fmax(clamped - upper, 0)
    rng = np.random.default_rng(10)
    points = [[np.array([v]), np.array([-1.0]), np.array([1.0])] for v in rng.uniform(-3, 3, 40)]
    verdict = exact.decide(residual(inside, (x, lower, upper)), points, seed=10)
    # three regions; the patterns also tell apart the comparisons of the branch not taken
    assert verdict.kind == "branches" and verdict.branches >= 3 and verdict.log2_bound < -100


def test_a_clamp_that_forgets_its_upper_bound_is_refuted():
    lower, upper = ca.SX.sym("lower"), ca.SX.sym("upper")
    clamped = ca.if_else(x < lower, lower, x)
    inside = ca.fmax(lower - clamped, 0) + ca.fmax(clamped - upper, 0)
    points = [[np.array([v]), np.array([-1.0]), np.array([1.0])] for v in np.linspace(-3, 3, 13)]
    verdict = exact.decide(residual(inside, (x, lower, upper)), points, seed=11)
    assert verdict.kind == "refuted"


def test_interval_refutation_encloses_a_transcendental_residual():
    text = exact.refute_by_intervals(residual(ca.tanh(x) - ca.tanh(x) * (1 + 1e-12)), [np.array([0.5])] * 3)
    assert "lies in [" in text and "so nonzero" in text
    assert exact.refute_by_intervals(residual(ca.tanh(x) - ca.tanh(x)), [np.array([0.5])] * 3) == ""


@pytest.mark.parametrize(("n", "prime"), [(2**61 - 1, True), (2**64 - 59, True), (561, False),
                                          (2**61 + 1, False), (3215031751, False)])  # fmt: skip
def test_miller_rabin(n, prime):
    assert exact.is_prime(n) is prime


def test_random_primes_are_61_bit_primes_and_reproducible():
    primes = [exact.random_prime(random.Random(s)) for s in range(5)]
    assert all(2**61 <= p < 2**62 and exact.is_prime(p) for p in primes)
    assert primes == [exact.random_prime(random.Random(s)) for s in range(5)]
