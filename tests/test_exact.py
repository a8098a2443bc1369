"""The exact decision of an identity (vdc_compose/exact.py) on small residuals whose truth is known."""

from __future__ import annotations

import dataclasses
import random
from fractions import Fraction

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
                                          (2**61 + 1, False), (3215031751, False), (1, False), (2, True),
                                          (997, True), (999, False), (1009, True), (1001, False),
                                          (997 * 2**61 + 1, False), (991 * 997, False)])  # fmt: skip
def test_miller_rabin(n, prime):
    assert exact.is_prime(n) is prime


def test_random_primes_are_61_bit_primes_and_reproducible():
    primes = [exact.random_prime(random.Random(s)) for s in range(5)]
    assert all(2**61 <= p < 2**62 and exact.is_prime(p) for p in primes)
    assert primes == [exact.random_prime(random.Random(s)) for s in range(5)]


# -- the planned pass (exact._plan, exact._evaluate) against the reference pass (exact._run) ----


class Scripted(random.Random):
    """A generator whose draws below p are scripted (then random): to force zero divisors and ties."""

    def __init__(self, seed, script=()):
        super().__init__(seed)
        self.script = list(script)
        self.draws = 0

    def randrange(self, *args):
        self.draws += 1
        return self.script.pop(0) if self.script else super().randrange(*args)


def passes_agree(expression, inputs, points, script=(), fixed=None, seeds=range(6)):
    """_run and the plan give the same outputs, state and draws on every branch pattern of the points."""
    function = ca.Function("r", list(inputs), [expression])
    program = exact._compile(function)
    matrix = exact._sample_matrix(function, points)
    fixed = exact._constant_inputs(program, matrix) if fixed is None else fixed
    compared = 0
    for decisions in exact._choices(program, matrix) if program.piecewise else [{}]:
        for candidate in exact._candidates(decisions):
            plan = exact._plan(program, candidate, fixed)
            assert plan is not None
            for seed in seeds:
                prime = exact.random_prime(random.Random(seed))
                planned = _one_pass(exact._Pass(prime, Scripted(seed, script)), plan, None, candidate, fixed)
                reference = _one_pass(exact._Pass(prime, Scripted(seed, script)), None, program, candidate, fixed)
                assert planned == reference
                compared += 1
    return compared


def _one_pass(state, plan, program, decisions, fixed):
    """What a pass gives _decide_pattern: outputs (or a zero division), draws, state."""
    try:
        if plan is not None:
            outputs = exact._evaluate(plan, state)
        else:
            outputs = exact._run(program, decisions, state, fixed)
        outputs = {k: dataclasses.astuple(v)[:1] + dataclasses.astuple(v)[2:] for k, v in outputs.items()}
    except exact.ZeroDivision:
        outputs = "zero division"
    faithful = state.faithful and not (state.trig_arguments & state.direct_uses) and \
        state.trig_arguments <= state.input_keys  # fmt: skip
    return outputs, state.rng.draws, state.rng.getstate(), faithful, state.substitutions, state.divisor_degree


def test_a_planned_pass_is_the_reference_pass_on_every_kind_of_node():
    a, b = ca.SX.sym("a", 2), ca.SX.sym("b")
    pieces = [
        a[0] * b + a[1] / (b + 3) - a[0] ** 2 + 2 * a[1],
        -ca.cos(b) * ca.sin(b) + ca.sin(b) / a[0],
        ca.sqrt(a[1] * a[1] + 1) * ca.tanh(b),
        ca.fmax(a[0], b) - ca.fmin(a[1], 0.25) + ca.fabs(b - a[1]),
        ca.sign(a[0]) * ca.if_else(ca.logic_and(a[0] < b, ca.logic_not(a[1] >= 0.5)), a[0], b * b),
        ca.if_else(ca.logic_or(a[0] == b, a[1] != 0), 1 / a[1], a[0]) + 0 * b + 1 * a[0] - (0 - b),
        -(a[0] * b),
    ]
    ops = {op for op, _, _ in exact._compile(ca.Function("r", [a, b], [ca.vertcat(*pieces)])).ops}
    wanted = {ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_SQ, ca.OP_NEG, ca.OP_DIV, ca.OP_INV, ca.OP_SIN,
              ca.OP_COS, ca.OP_SQRT, ca.OP_TANH, ca.OP_FMAX, ca.OP_FMIN, ca.OP_FABS, ca.OP_SIGN, ca.OP_LT, ca.OP_LE,
              ca.OP_EQ, ca.OP_NE, ca.OP_IF_ELSE_ZERO, ca.OP_AND, ca.OP_OR, ca.OP_NOT}  # fmt: skip
    assert wanted - ops == set()  # (OP_TWICE: CasADi writes 2 x as a product here)
    rng = np.random.default_rng(3)
    points = [[rng.uniform(-1, 1, 2), rng.uniform(-1, 1, 1)] for _ in range(30)]
    points += [[np.array([0.5, 0.5]), np.array([0.5])], [np.array([0.0, 0.0]), np.array([0.0])]]  # ties
    assert passes_agree(ca.vertcat(*pieces), (a, b), points) > 30
    # a fixed input (a parameter at its nominal value) enters as its rational constant
    assert passes_agree(ca.vertcat(*pieces), (a, b), points, fixed={(0, 1): Fraction(3, 8)}) > 30


def test_a_planned_pass_raises_a_zero_division_at_the_same_draw():
    # x drawn 0: 1/x divides by zero; 1 + t^2 = 0 for t^2 = -1 mod p has no scripted analogue, so x only
    for script in ([0], [5, 0], [0, 0, 7]):
        assert passes_agree(ca.vertcat(1 / x + y, ca.sin(z) / (y - 1)), (x, y, z), samples(3), script=script)


def test_a_tie_at_equal_values_is_harmless_in_the_plan_as_in_the_reference():
    # fmax(x y, y x): two structures of one value, tied at every sample; fmax(x, y) tied at x = y
    points = [[np.array([0.5]), np.array([0.5]), np.array([1.0])], [np.array([0.2]), np.array([0.7]), np.array([1.0])]]
    assert passes_agree(ca.vertcat(ca.fmax(x * y, y * x) - x * y, ca.fmax(x, y) - y), (x, y, z), points)
    # draws that make x = y mod p: the reference calls that tie harmless, and so must the plan
    assert passes_agree(ca.vertcat(ca.fmax(x, y) - y), (x, y, z), points, script=[9, 9], seeds=[1])


def test_identities_with_one_instruction_list_share_plans_and_keep_their_verdicts():
    u, v = ca.SX.sym("link_02.q"), ca.SX.sym("link_02.dq")
    first = residual(ca.fmax(x, y) * z - ca.fmax(y, x) * z)
    second = ca.Function("r", [u, v, z], [ca.fmax(u, v) * z - ca.fmax(v, u) * z, 1])  # renamed symbols
    points = samples()
    plans = {}
    alone = [exact.decide(f, points, seed=12) for f in (first, second)]
    shared = [exact.decide(f, points, seed=12, plans=plans) for f in (first, second)]
    assert shared == alone and shared[0].holds
    count = len(plans)
    exact.decide(second, points, seed=13, plans=plans)
    assert len(plans) == count  # the renamed copy found the first one's plans


def test_a_fault_in_one_of_two_identical_identities_is_refuted_with_shared_plans():
    # the same instructions but one constant: a plan shared by name or shape alone would call it zero
    good = residual(ca.sin(x) * y * z * 3 - z * y * ca.sin(x) * 1.5 * 2)
    bad = residual(ca.sin(x) * y * z * 3 - z * y * ca.sin(x) * 1.5 * (2 + 4e-12))
    assert [op for op, _, _ in exact._compile(good).ops] == [op for op, _, _ in exact._compile(bad).ops]
    plans = {}
    assert exact.decide(good, samples(), seed=14, plans=plans).holds
    assert exact.decide(bad, samples(), seed=14, plans=plans).kind == "refuted"


def test_a_selection_on_a_condition_that_is_not_a_comparison_is_left_to_the_reference_pass():
    function = residual(ca.if_else(x, y, z) - y)  # the condition x is a variable, not a fixed 0 or 1
    program = exact._compile(ca.Function("r", [x, y, z], [function.call([x, y, z])[0]]))
    assert exact._plan(program, {}, {}) is None
    verdict = exact.decide(function, samples(), seed=15)
    assert verdict.kind == "undecided" and "not a comparison" in verdict.reason
