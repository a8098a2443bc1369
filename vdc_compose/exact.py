"""Exact decision of a ledger identity: its residual evaluated over a random prime field.

The residual's CasADi instruction list is run in integer arithmetic modulo a random prime
p (2^61 < p < 2^62), once per point, at points drawn uniformly from F_p. Non-rational nodes
are made rational first: sin and cos of one argument through the tangent half-angle
(s = 2t/(1+t^2), c = (1-t^2)/(1+t^2) with t fresh), every other transcendental node (sqrt,
tanh) by a fresh variable, and every piecewise node (fmax, fabs, comparisons, if_else) by
the branch a floating-point sample point takes. A residual that is zero for every value of
the fresh variables is zero at their true values, so "zero" is a proof (for the branches
decided); the degree and coefficient size of the resulting rational function are
propagated through the graph and bound a false "zero" (Schwartz-Zippel over F_p, and the
chance that p divides every coefficient). See docs/certificate.md for the argument.
"""

from __future__ import annotations

import dataclasses
import math
import random
from dataclasses import dataclass, field
from fractions import Fraction

import casadi as ca
import numpy as np

TARGET_LOG2_BOUND = -100.0  # decide an identity only with P(false "holds") below 2^-100
PRIME_BITS = 61  # primes are drawn from [2^61, 2^62)
# primes in [2^61, 2^62) >= 2^62/ln 2^62 - 1.25506 * 2^61/ln 2^61 > 2^55 (Rosser-Schoenfeld)
LOG2_PRIME_COUNT = 55.0
MAX_POINTS = 12
MAX_RETRIES = 8  # resamples of a point that divides by zero modulo p

_COMPARISONS = {ca.OP_LT, ca.OP_LE, ca.OP_EQ, ca.OP_NE}
_FREE = {ca.OP_SQRT: "sqrt", ca.OP_TANH: "tanh", ca.OP_EXP: "exp", ca.OP_LOG: "log",
         ca.OP_ATAN: "atan", ca.OP_ATAN2: "atan2", ca.OP_TAN: "tan", ca.OP_ASIN: "asin",
         ca.OP_ACOS: "acos", ca.OP_SINH: "sinh", ca.OP_COSH: "cosh", ca.OP_ERF: "erf",
         ca.OP_FLOOR: "floor", ca.OP_CEIL: "ceil", ca.OP_FMOD: "fmod", ca.OP_POW: "pow"}  # fmt: skip


class NotRational(Exception):
    """The residual holds an operation this method cannot make rational."""


class ZeroDivision(Exception):
    """A denominator vanished modulo p at this point: draw another."""


@dataclass(frozen=True)
class Verdict:
    """How an identity was decided exactly, or why it could not be.

    ``kind``: "randomized" (rational after substitution, every output element zero at
    ``points`` random points of F_p), "branches" (the same on each of ``branches``
    branch patterns the sample points reach), "refuted" (an exact nonzero value that is a
    counterexample), or "undecided" (``reason`` says why; the caller falls back).
    """

    kind: str
    points: int = 0
    degree: int = 0
    log2_bound: float = 0.0  # log2 of the probability that a false identity reads "holds"
    branches: int = 1
    substitutions: tuple[str, ...] = ()
    reason: str = ""
    witness: str = ""  # for a refutation: the nonzero residual element and its value mod p
    fixed: tuple[str, ...] = ()  # inputs held at their sampled (nominal) values, not free

    @property
    def holds(self) -> bool:
        return self.kind in ("structural", "randomized", "branches")


@dataclass
class _Slot:
    """One value of a pass: mod-p value, structural key, degrees and log2 heights."""

    value: int
    key: int
    num_degree: int = 0
    den_degree: int = 0
    num_height: float = 0.0  # log2 of the l1 norm of the integer numerator's coefficients
    den_height: float = 0.0
    den_one: bool = True
    tied: bool = False  # depends on a branch decided at a sample on its boundary


@dataclass(frozen=True)
class _Program:
    """The residual's instruction list, with each argument named by the instruction that made it."""

    ops: tuple[tuple[int, tuple[int, ...], object], ...]  # (op, argument instructions, input/const/element)
    piecewise: tuple[int, ...]  # instructions fixed to a branch
    cones: tuple[tuple[int, tuple[int, ...]], ...]  # per output element: the piecewise nodes it depends on, sorted
    nodes: ca.Function | None  # the values _choices reads (rows), at the floating-point sample points
    rows: tuple[int, ...]  # the instructions nodes computes: arguments of piecewise nodes, comparisons
    offsets: tuple[int, ...]  # first row of each input in the sample matrix
    fingerprint: int  # hash of ops, the key under which identities share plans


@dataclass
class _Pass:
    """The state of one evaluation: field, fresh variables and what was substituted."""

    prime: int
    rng: random.Random
    keys: dict = field(default_factory=dict)
    fresh: dict = field(default_factory=dict)  # structural key of a replaced node -> value mod p
    substitutions: set = field(default_factory=set)
    trig_arguments: set = field(default_factory=set)
    direct_uses: set = field(default_factory=set)
    input_keys: set = field(default_factory=set)
    divisor_degree: int = 0
    faithful: bool = True  # every replaced node is determined by the point (a counterexample is real)

    def key(self, *parts) -> int:
        return self.keys.setdefault(parts, len(self.keys))

    def draw(self) -> int:
        return self.rng.randrange(self.prime)


def decide(function: ca.Function, samples: list[list[np.ndarray]], seed: int, plans: dict | None = None) -> Verdict:
    """Decide ``function``'s first output (the residual) == 0 exactly, or say why not.

    ``samples`` are floating-point points (one array per input) that fix the branches of
    piecewise nodes; ``seed`` makes the primes and points reproducible. ``plans`` (any dict,
    kept by the caller) lets identities with the same instruction list share the structure
    of their passes (_plan); the verdict is the same with or without it.
    """
    return decide_at(function, _sample_matrix(function, samples) if samples else None, seed, plans)


def decide_at(function: ca.Function, matrix: np.ndarray | None, seed: int, plans: dict | None = None) -> Verdict:
    """As ``decide``, the samples given as one matrix (input elements, inputs concatenated, x samples)."""
    plans = {} if plans is None else plans
    residual = ca.Function("residual", function.sx_in(), [function.call(function.sx_in())[0]])
    if residual.nnz_out(0) == 0:
        return Verdict("structural", reason="no nonzero element")
    rng = random.Random(seed)
    try:
        program = _compile(residual)
        choices = _choices(program, matrix) if program.piecewise else [{}]
        verdict = _decide(program, choices, rng, {}, plans)
        fixed = _constant_inputs(program, matrix)
        if verdict.holds or not fixed:
            return verdict
        # Some identities hold only at the parameter values the samples hold fixed (a sign
        # parameter of +-1, say): decide them there, as the floating-point test does.
        again = _decide(program, choices, rng, fixed, plans)
        if again.kind == "undecided":
            return Verdict("undecided", reason=verdict.reason or again.reason)
        names = _input_names(function)
        return dataclasses.replace(again, fixed=tuple(sorted({names[i] for i, _ in fixed})))
    except NotRational as exc:
        return Verdict("undecided", reason=str(exc))


def _input_names(function: ca.Function) -> list[str]:
    """The inputs' symbol names without their owner ("lift_cylinder.mount_a" -> "mount_a")."""
    names = []
    for symbol in function.sx_in():
        name = symbol.name() if symbol.numel() == 1 else symbol[0].name().rsplit("_", 1)[0]
        names.append(name.split(".", 1)[-1])
    return names


def _sample_matrix(function: ca.Function, samples: list[list[np.ndarray]]) -> np.ndarray:
    """The samples as one matrix: input elements (inputs concatenated) x samples."""
    return np.vstack([np.column_stack([np.ravel(np.asarray(sample[i], dtype=float)) for sample in samples])
                      for i in range(function.n_in())])  # fmt: skip


def _constant_inputs(program: _Program, matrix: np.ndarray | None) -> dict[tuple[int, int], Fraction]:
    """Input elements with one value in every sample (parameters at their nominal values)."""
    if matrix is None:
        return {}
    offsets = program.offsets
    constant = np.all(matrix == matrix[:, :1], axis=1) & np.isfinite(matrix[:, 0])
    return {extra: Fraction(float(matrix[offsets[extra[0]] + extra[1], 0]))
            for op, _, extra in program.ops
            if op == ca.OP_INPUT and constant[offsets[extra[0]] + extra[1]]}  # fmt: skip


def _compile(function: ca.Function) -> _Program:
    producer: dict[int, int] = {}
    ops, piecewise, cones = [], [], []
    cone: dict[int, frozenset[int]] = {}
    for k in range(function.n_instructions()):
        op = function.instruction_id(k)
        args = function.instruction_input(k)
        out = function.instruction_output(k)
        if op == ca.OP_INPUT:
            ops.append((op, (), tuple(args)))
            cone[k] = frozenset()
        elif op == ca.OP_OUTPUT:
            ops.append((op, (producer[args[0]],), out[1]))
            cones.append((out[1], tuple(sorted(cone[producer[args[0]]]))))
            continue
        elif op == ca.OP_CONST:
            value = function.instruction_constant(k)
            if not math.isfinite(value):
                raise NotRational(f"a non-finite constant ({value})")
            ops.append((op, (), value))
            cone[k] = frozenset()
        else:
            if op not in _KNOWN:
                raise NotRational(f"operation {_name(op)}")
            made = tuple(producer[a] for a in args)
            ops.append((op, made, None))
            cone[k] = frozenset().union(*(cone[a] for a in made))
            if op in _PIECEWISE:
                piecewise.append(k)
                cone[k] = cone[k] | {k}
        producer[out[0]] = k
    read = {a for k in piecewise for a in ops[k][1]} | {k for k in piecewise if ops[k][0] not in _BY_ARGUMENTS}
    rows = tuple(sorted(k for k in read if ops[k][0] != ca.OP_INPUT))  # inputs: read from the samples
    nodes = ca.Function("nodes", function.sx_in(), [function.instructions_sx()[list(rows)]]) if rows else None
    offsets = tuple(int(v) for v in np.cumsum([0] + [function.numel_in(i) for i in range(function.n_in())]))
    ops = tuple(ops)
    return _Program(ops, tuple(piecewise), tuple(cones), nodes, rows, offsets, hash(ops))


def _decide(program: _Program, choices: list[dict], rng: random.Random, fixed: dict, plans: dict) -> Verdict:
    """Decide on each branch pattern the samples reach (one pattern when nothing is piecewise).

    A sample on a branch boundary (a tie) is tried as it fell and with its tied branches
    flipped (the neighbouring region); an element decided only there counts where it is zero.
    """
    # each pattern decided to 2^-100 / (most patterns there can be), so that their union is below 2^-100
    target = TARGET_LOG2_BOUND - math.log2(2 * len(choices))
    covered: set[tuple] = set()
    elements: set[int] = set()
    patterns, worst, total_points, max_degree = 0, -math.inf, 0, 0
    substitutions: set[str] = set()
    for decisions in choices:
        for candidate in _candidates(decisions):
            # an element's region: the branches of the piecewise nodes it depends on (fixed per element)
            signatures = {index: (index, tuple(candidate[k][0] for k in nodes)) for index, nodes in program.cones}
            if all(signature in covered for signature in signatures.values()):
                continue
            verdict, decided = _decide_pattern(program, candidate, rng, fixed, target, plans)
            if verdict.kind != "randomized":
                return verdict
            new = {signatures[index] for index in decided} - covered
            if not new:
                continue
            covered |= new
            elements |= decided
            patterns += 1
            worst = max(worst, verdict.log2_bound)
            total_points += verdict.points
            max_degree = max(max_degree, verdict.degree)
            substitutions.update(verdict.substitutions)
    missing = sorted({index for index, _ in program.cones} - elements)
    if missing:
        return Verdict("undecided", reason=f"residual element(s) {', '.join(map(str, missing))} vanish at no sample "
                                           "off a branch boundary")  # fmt: skip
    kind = "branches" if program.piecewise else "randomized"
    bound = worst + math.log2(patterns)  # a union over the patterns, each decided with its own points
    return Verdict(kind, total_points, max_degree, bound, patterns, tuple(sorted(substitutions)))


def _candidates(decisions: dict) -> list[dict]:
    """The branches as the sample took them and, if it sits on a boundary, with the ties flipped."""
    tied = [k for k, (_, tie) in decisions.items() if tie]
    if not tied:
        return [decisions]
    flipped = dict(decisions)
    for k in tied:
        choice = decisions[k][0]
        flipped[k] = ((not choice) if isinstance(choice, bool) else float(choice == 0.0), True)
    return [decisions, flipped]


def _node_values(program: _Program, matrix: np.ndarray) -> dict[int, np.ndarray]:
    """{instruction: its value at each sample} for the instructions _choices reads."""
    offsets = program.offsets
    values = {}
    if program.nodes is not None:
        stacked = [matrix[offsets[i] : offsets[i + 1]] for i in range(program.nodes.n_in())]
        values = dict(zip(program.rows, np.array(program.nodes.map(matrix.shape[1])(*stacked))))  # rows x samples
    for k in program.piecewise:
        for a in program.ops[k][1]:
            op, _, extra = program.ops[a]
            if op == ca.OP_INPUT:
                values[a] = matrix[offsets[extra[0]] + extra[1]]
    return values


def _choices(program: _Program, matrix: np.ndarray | None) -> list[dict]:
    """The distinct {piecewise node: (branch taken, sample on its boundary)} of the samples."""
    if matrix is None:
        raise NotRational("piecewise operations and no sample point to fix their branches")
    values = _node_values(program, matrix)
    choice_rows, tie_rows = [], []
    for k in program.piecewise:
        op, args, _ = program.ops[k]
        a = values[args[0]]
        b = values[args[1]] if len(args) > 1 else None
        if not np.all(np.isfinite(a)) or (b is not None and not np.all(np.isfinite(b))):
            raise NotRational(f"piecewise operation {_name(op)} without a finite sample value to fix its branch")
        if op in (ca.OP_FMAX, ca.OP_FMIN):
            choice, tie = (a >= b) if op == ca.OP_FMAX else (a <= b), _tie(a - b, a, b)
        elif op in (ca.OP_FABS, ca.OP_SIGN):
            choice, tie = (a >= 0) if op == ca.OP_FABS else values[k], _tie(a, a)
        else:  # comparisons: the node's own value, 0 or 1
            choice, tie = values[k], _tie(a - b, a, b)
        choice_rows.append(np.asarray(choice, dtype=float))
        tie_rows.append(tie)
    table = np.vstack([*choice_rows, *tie_rows]).T  # samples x (choices, ties)
    _, first = np.unique(table, axis=0, return_index=True)
    boolean = [program.ops[k][0] in (ca.OP_FMAX, ca.OP_FMIN, ca.OP_FABS) for k in program.piecewise]
    n = len(program.piecewise)
    return [{k: (bool(row[i]) if boolean[i] else row[i], bool(row[n + i])) for i, k in enumerate(program.piecewise)}
            for row in table[np.sort(first)].tolist()]  # fmt: skip


def _tie(difference: np.ndarray, *scale: np.ndarray) -> np.ndarray:
    """The sample sits within rounding of the node's branch boundary."""
    size = np.maximum.reduce([np.ones_like(difference), *(np.abs(s) for s in scale)])
    return ~(np.abs(difference) > 1e-9 * size)


def _decide_pattern(program: _Program, decisions: dict, rng: random.Random, fixed: dict,
                    target: float, plans: dict) -> tuple[Verdict, set[int]]:  # fmt: skip
    """Evaluate at random points of random prime fields until the bound is below target.

    Returns the verdict and the output elements it decides (all but those that are nonzero
    on a branch taken at a boundary sample, which say nothing about any region).
    """
    points, log2_sum, degree = 0, 0.0, 0
    substitutions: set[str] = set()
    decided: set[int] | None = None
    plan = _shared_plan(program, decisions, fixed, plans)
    while points < MAX_POINTS:
        prime = random_prime(rng)
        for _ in range(MAX_RETRIES):
            state = _Pass(prime, rng)
            try:
                outputs = _pass(program, plan, decisions, state, fixed)
                break
            except ZeroDivision:
                continue
        else:
            return Verdict("undecided", reason="a denominator vanishes modulo p at every point tried"), set()
        points += 1
        substitutions |= state.substitutions
        for index, slot in outputs.items():
            if slot.value == 0 or slot.tied:
                continue
            value = slot.value if slot.value < prime // 2 else slot.value - prime
            witness = f"residual element {index} = {value} mod p = {prime}, so nonzero over Q"
            faithful = state.faithful and not (state.trig_arguments & state.direct_uses) and \
                state.trig_arguments <= state.input_keys  # fmt: skip
            if faithful:
                return Verdict("refuted", points, slot.num_degree, 0.0, 1, tuple(sorted(substitutions)),
                               witness=witness), set()  # fmt: skip
            return Verdict("undecided", reason=f"nonzero once {', '.join(sorted(substitutions))} are free values; "
                                               "the identity depends on their true values"), set()  # fmt: skip
        zero = {index for index, slot in outputs.items() if slot.value == 0}
        decided = zero if decided is None else decided & zero
        if not decided:
            return Verdict("randomized"), set()
        # per point and element: P(zero | nonzero) <= (deg/p + P(p | every coefficient)) / P(no zero division)
        bounds = []
        for index in decided:
            slot = outputs[index]
            degree = max(degree, slot.num_degree)
            field_part = slot.num_degree / prime
            prime_part = math.ceil(max(slot.num_height, 1.0) / PRIME_BITS) * 2.0**-LOG2_PRIME_COUNT
            retry = max(1.0 - state.divisor_degree / prime, 0.5)
            bounds.append(math.log2(max(field_part + prime_part, 2.0**-200) / retry))
        log2_sum += max(bounds) + math.log2(len(bounds))  # a union over the elements
        if points >= 2 and log2_sum <= target:
            break
    if log2_sum > target:
        return Verdict("undecided", reason=f"degree {degree} too high for a bound below 2^{target:.0f}"), set()
    return Verdict("randomized", points, degree, log2_sum, 1, tuple(sorted(substitutions))), decided or set()


def _shared_plan(program: _Program, decisions: dict, fixed: dict, plans: dict) -> _Plan | None:
    """The plan of these decisions and fixed inputs, made once per distinct instruction list."""
    key = (program.fingerprint, tuple(sorted(decisions.items())), tuple(sorted(fixed.items())))
    if key in plans and plans[key][0] == program.ops:  # the whole list compared, not just its hash
        return plans[key][1]
    plan = _plan(program, decisions, fixed)
    plans.setdefault(key, (program.ops, plan))
    return plan


def _pass(program: _Program, plan: _Plan | None, decisions: dict, state: _Pass, fixed: dict) -> dict[int, _Slot]:
    """One pass: by the plan where there is one, else by _run."""
    return _run(program, decisions, state, fixed) if plan is None else _evaluate(plan, state)


def _run(program: _Program, decisions: dict, state: _Pass, fixed: dict) -> dict[int, _Slot]:
    """One pass over the instruction list modulo ``state.prime``; {output element: slot}.
    The reference; _plan and _evaluate do the same pass faster."""
    p = state.prime
    work: list[_Slot | None] = [None] * len(program.ops)
    outputs: dict[int, _Slot] = {}
    for k, (op, args, extra) in enumerate(program.ops):
        if op == ca.OP_INPUT and extra in fixed:
            work[k] = _rational(fixed[extra], p, state)
        elif op == ca.OP_INPUT:
            key = state.key("input", *extra)
            state.input_keys.add(key)
            work[k] = _Slot(state.fresh.setdefault(key, state.draw()), key, 1, 0)
        elif op == ca.OP_OUTPUT:
            outputs[extra] = work[args[0]]
        elif op == ca.OP_CONST:
            work[k] = _constant(extra, p, state)
        else:
            a = work[args[0]]
            b = work[args[1]] if len(args) > 1 else None
            if op not in (ca.OP_SIN, ca.OP_COS):
                state.direct_uses.add(a.key)
                if b is not None:
                    state.direct_uses.add(b.key)
            branch = decisions.get(k, (None, False))
            result = _apply(op, a, b, branch, state)
            tied = a.tied or (b is not None and b.tied) or (branch[1] and not _harmless_tie(op, a, b))
            work[k] = dataclasses.replace(result, tied=True) if tied and not result.tied else result
    return outputs


# -- the same pass with its structure precomputed ------------------------------------------
#
# Everything _run computes except the values mod p (structural keys, degrees, heights, ties,
# which nodes draw a fresh value, the shortcuts x + 0 = x ...) depends only on the instruction
# list, the branch decisions and the fixed inputs, not on the prime or the point. _plan walks
# the list once and records the arithmetic left to do as register steps; _evaluate runs them
# per point (the same draws from the same generator in the same order, so the same values).
# A plan is a pure function of (instructions, decisions, fixed), so identities with the same
# instruction list (the same kind in two places of a chain) share it by that key: only this
# bookkeeping is shared, every identity is still evaluated at its own primes and points.

_DRAW, _ADD, _SUB, _MUL, _NEG, _DIV, _SIN, _COS = range(8)
_NO_TIES, _ALWAYS = frozenset(), frozenset({-1})  # -1: tied whatever the values


@dataclass(frozen=True)
class _Plan:
    """One pass of _run without its values: register steps, and what _run learns of the structure."""

    registers: int
    constants: tuple[tuple[int, int, int], ...]  # (register, numerator, denominator)
    steps: tuple[tuple[int, int, int, int], ...]  # (code, destination, argument, argument)
    ties: tuple[tuple[int, int], ...]  # fmax/fmin at a boundary sample: tied unless these registers are equal
    outputs: tuple[tuple[int, int, _Slot, frozenset[int]], ...]  # (element, register, slot, ties it depends on)
    substitutions: frozenset[str]
    faithful: bool
    trig_arguments: frozenset[int]  # structural keys, as _run's state holds them (for the faithfulness test)
    direct_uses: frozenset[int]
    input_keys: frozenset[int]
    divisor_degree: int


class _Unplanned(Exception):
    """A case _plan leaves to _run (a condition that is not a fixed 0 or 1)."""


class _Planner:
    """The walk of _plan: _run's logic on slots that carry a register instead of a value."""

    def __init__(self) -> None:
        self.keys: dict = {}
        self.fresh: dict = {}  # fresh key -> register of its first draw
        self.known: dict[int, Fraction] = {}  # register -> exact value, for constants
        self.const_registers: dict[Fraction, int] = {}
        self.constants: list[tuple[int, int, int]] = []
        self.steps: list[tuple[int, int, int, int]] = []
        self.ties: list[tuple[int, int]] = []
        self.registers = 1  # register 0 receives the draws that a known fresh key discards
        self.substitutions: set[str] = set()
        self.trig_arguments: set[int] = set()
        self.direct_uses: set[int] = set()
        self.input_keys: set[int] = set()
        self.faithful = True
        self.divisor_degree = 0
        self.zero = self.key("const", Fraction(0))
        self.one = self.key("const", Fraction(1))

    def key(self, *parts) -> int:
        return self.keys.setdefault(parts, len(self.keys))

    def register(self) -> int:
        self.registers += 1
        return self.registers - 1

    def step(self, code: int, a: int = 0, b: int = 0) -> int:
        destination = self.register()
        self.steps.append((code, destination, a, b))
        return destination

    def draw(self, fresh_key) -> int:
        """A draw of _Pass.draw, kept where the key is new (as fresh.setdefault does)."""
        if fresh_key in self.fresh:
            self.steps.append((_DRAW, 0, 0, 0))
            return self.fresh[fresh_key]
        self.fresh[fresh_key] = self.step(_DRAW)
        return self.fresh[fresh_key]

    def rational(self, exact: Fraction) -> _Slot:
        if exact not in self.const_registers:
            register = self.register()
            self.const_registers[exact] = register
            self.known[register] = exact
            self.constants.append((register, exact.numerator, exact.denominator))
        num, den = exact.numerator, exact.denominator
        return _Slot(self.const_registers[exact], self.key("const", exact), 0, 0,
                     math.log2(abs(num)) if num else 0.0, math.log2(den), den == 1)  # fmt: skip

    def constant(self, value: float) -> _Slot:
        return self.rational(Fraction(value))

    def apply(self, op: int, a: _Slot, b: _Slot | None, decision) -> _Slot:  # mirrors _apply
        if op in (ca.OP_ADD, ca.OP_SUB) and b.key == self.zero:
            return a
        if op == ca.OP_ADD and a.key == self.zero:
            return b
        if op == ca.OP_SUB and a.key == self.zero:
            return self.negation(b)
        if op == ca.OP_MUL and (a.key == self.one or b.key == self.one):
            return b if a.key == self.one else a
        if op in (ca.OP_ADD, ca.OP_SUB):
            value = self.step(_ADD if op == ca.OP_ADD else _SUB, a.value, b.value)
            if a.den_one and b.den_one:
                return _Slot(value, self.key(op, a.key, b.key), max(a.num_degree, b.num_degree), 0,
                             _log2_add(a.num_height, b.num_height), 0.0, True)  # fmt: skip
            return _Slot(value, self.key(op, a.key, b.key),
                         max(a.num_degree + b.den_degree, b.num_degree + a.den_degree), a.den_degree + b.den_degree,
                         _log2_add(a.num_height + b.den_height, b.num_height + a.den_height),
                         a.den_height + b.den_height, False)  # fmt: skip
        if op == ca.OP_MUL:
            return _product(a, b, self.step(_MUL, a.value, b.value), self.key(op, a.key, b.key))
        if op == ca.OP_SQ:
            return _product(a, a, self.step(_MUL, a.value, a.value), self.key(ca.OP_MUL, a.key, a.key))
        if op == ca.OP_TWICE:
            two = self.constant(2.0)
            return _product(two, a, self.step(_MUL, two.value, a.value), self.key(ca.OP_MUL, two.key, a.key))
        if op == ca.OP_NEG:
            return self.negation(a)
        if op in (ca.OP_DIV, ca.OP_INV):
            if op == ca.OP_INV:
                a, b = self.constant(1.0), a
            self.divisor_degree += b.num_degree + b.den_degree
            return _Slot(self.step(_DIV, a.value, b.value), self.key(ca.OP_DIV, a.key, b.key),
                         a.num_degree + b.den_degree, a.den_degree + b.num_degree, a.num_height + b.den_height,
                         a.den_height + b.num_height, False)  # fmt: skip
        if op in (ca.OP_SIN, ca.OP_COS):
            self.substitutions.add("sin/cos (tangent half-angle)")
            self.trig_arguments.add(a.key)
            t = self.draw(("tan_half", a.key))
            self.divisor_degree += 2
            if op == ca.OP_SIN:
                return _Slot(self.step(_SIN, t), self.key(op, a.key), 1, 2, 1.0, 1.0, False)
            return _Slot(self.step(_COS, t), self.key(op, a.key), 2, 2, 1.0, 1.0, False)
        if op in _FREE:
            self.substitutions.add(_FREE[op])
            self.faithful = False
            key = self.key(op, a.key, b.key if b is not None else None)
            return _Slot(self.draw(("free", key)), key, 1, 0, 0.0, 0.0, True)
        if op in _SELECTIONS:
            return self.selection(op, a, b)
        self.substitutions.add("branches of fmax/fmin/fabs/sign/comparisons")
        choice, _ = decision
        if op in (ca.OP_FMAX, ca.OP_FMIN):
            return a if choice else b
        if op == ca.OP_FABS:
            return a if choice else self.negation(a)
        return self.constant(float(choice))

    def negation(self, a: _Slot) -> _Slot:
        return _Slot(self.step(_NEG, a.value), self.key(ca.OP_NEG, a.key), a.num_degree, a.den_degree,
                     a.num_height, a.den_height, a.den_one)  # fmt: skip

    def selection(self, op: int, a: _Slot, b: _Slot | None) -> _Slot:  # mirrors _selection
        truth = []
        for condition in (a, b) if op in (ca.OP_AND, ca.OP_OR) else (a,):
            if condition.num_degree or condition.den_degree or self.known.get(condition.value) not in (0, 1):
                raise _Unplanned  # _run raises NotRational here (or meets a constant equal to 0 or 1 mod p)
            truth.append(bool(self.known[condition.value]))
        if op == ca.OP_IF_ELSE_ZERO:
            return b if truth[0] else self.constant(0.0)
        if op == ca.OP_NOT:
            return self.constant(float(not truth[0]))
        return self.constant(float(truth[0] and truth[1] if op == ca.OP_AND else truth[0] or truth[1]))

    def tie(self, op: int, a: _Slot, b: _Slot | None) -> frozenset[int]:
        """A node decided at a sample on its boundary: tied (_ALWAYS), or for fmax/fmin tied
        where its arguments differ (_harmless_tie), which only the values tell."""
        if op not in (ca.OP_FMAX, ca.OP_FMIN):
            return _ALWAYS
        if a.value == b.value:  # one register: equal at every point
            return _NO_TIES
        self.ties.append((a.value, b.value))
        return frozenset({len(self.ties) - 1})


def _plan(program: _Program, decisions: dict, fixed: dict) -> _Plan | None:
    """The structure of _run's pass for these decisions and fixed inputs (None: leave it to _run)."""
    planner = _Planner()
    work: list[_Slot | None] = [None] * len(program.ops)
    ties: list[frozenset[int]] = [_NO_TIES] * len(program.ops)  # _run's "tied" flags, as conditions
    outputs: dict[int, tuple[_Slot, frozenset[int]]] = {}
    try:
        for k, (op, args, extra) in enumerate(program.ops):
            if op == ca.OP_INPUT and extra in fixed:
                work[k] = planner.rational(fixed[extra])
            elif op == ca.OP_INPUT:
                key = planner.key("input", *extra)
                planner.input_keys.add(key)
                work[k] = _Slot(planner.draw(key), key, 1, 0)
            elif op == ca.OP_OUTPUT:
                outputs[extra] = work[args[0]], ties[args[0]]
            elif op == ca.OP_CONST:
                work[k] = planner.constant(extra)
            else:
                a = work[args[0]]
                b = work[args[1]] if len(args) > 1 else None
                if op not in (ca.OP_SIN, ca.OP_COS):
                    planner.direct_uses.add(a.key)
                    if b is not None:
                        planner.direct_uses.add(b.key)
                branch = decisions.get(k, (None, False))
                work[k] = planner.apply(op, a, b, branch)
                ties[k] = ties[args[0]] | ties[args[1]] if len(args) > 1 else ties[args[0]]
                if branch[1]:
                    ties[k] = ties[k] | planner.tie(op, a, b)
    except _Unplanned:
        return None
    return _Plan(planner.registers, tuple(planner.constants), tuple(planner.steps), tuple(planner.ties),
                 tuple((index, slot.value, slot, tied) for index, (slot, tied) in outputs.items()),
                 frozenset(planner.substitutions), planner.faithful, frozenset(planner.trig_arguments),
                 frozenset(planner.direct_uses), frozenset(planner.input_keys), planner.divisor_degree)  # fmt: skip


def _evaluate(plan: _Plan, state: _Pass) -> dict[int, _Slot]:
    """The plan's pass modulo ``state.prime``: the outputs _run returns and the state it leaves
    (ZeroDivision at the same draw as _run raises it)."""
    p, rng = state.prime, state.rng
    value = [0] * plan.registers
    for register, num, den in plan.constants:
        value[register] = num % p * pow(den, -1, p) % p
    for code, destination, a, b in plan.steps:
        if code == _MUL:
            value[destination] = value[a] * value[b] % p
        elif code == _ADD:
            value[destination] = (value[a] + value[b]) % p
        elif code == _SUB:
            value[destination] = (value[a] - value[b]) % p
        elif code == _DRAW:
            value[destination] = rng.randrange(p)
        elif code == _NEG:
            value[destination] = -value[a] % p
        elif code == _DIV:
            if value[b] == 0:
                raise ZeroDivision
            value[destination] = value[a] * pow(value[b], -1, p) % p
        else:  # _SIN, _COS: the tangent half-angle of t
            t = value[a]
            denominator = (1 + t * t) % p
            if denominator == 0:
                raise ZeroDivision
            numerator = 2 * t if code == _SIN else 1 - t * t
            value[destination] = numerator * pow(denominator, -1, p) % p
    differ = [value[a] != value[b] for a, b in plan.ties]
    state.substitutions, state.faithful = set(plan.substitutions), plan.faithful
    state.trig_arguments, state.direct_uses = set(plan.trig_arguments), set(plan.direct_uses)
    state.input_keys, state.divisor_degree = set(plan.input_keys), plan.divisor_degree
    return {index: dataclasses.replace(slot, value=value[register], tied=any(i == -1 or differ[i] for i in tied))
            for index, register, slot, tied in plan.outputs}  # fmt: skip


def _constant(value: float, p: int, state: _Pass) -> _Slot:
    return _rational(Fraction(value), p, state)


def _rational(exact: Fraction, p: int, state: _Pass) -> _Slot:
    num, den = exact.numerator, exact.denominator
    return _Slot(num % p * pow(den, -1, p) % p, state.key("const", exact), 0, 0,
                 math.log2(abs(num)) if num else 0.0, math.log2(den), den == 1)  # fmt: skip


def _log2_add(x: float, y: float) -> float:
    return max(x, y) + 1.0


def _apply(op: int, a: _Slot, b: _Slot | None, decision, state: _Pass) -> _Slot:
    p = state.prime
    # x + 0 = x, x - 0 = x, 0 + x = x, x * 1 = x: keep x's own structural key, so that a
    # selection written as if_else (if_else_zero(c, a) + if_else_zero(!c, b) on a fixed
    # branch) is the same node as the value it selects (a sqrt of it is one free variable)
    zero, one = state.key("const", Fraction(0)), state.key("const", Fraction(1))
    if op in (ca.OP_ADD, ca.OP_SUB) and b.key == zero:
        return a
    if op == ca.OP_ADD and a.key == zero:
        return b
    if op == ca.OP_SUB and a.key == zero:
        return _negation(b, state)
    if op == ca.OP_MUL and (a.key == one or b.key == one):
        return b if a.key == one else a
    if op in (ca.OP_ADD, ca.OP_SUB):
        value = (a.value + b.value) % p if op == ca.OP_ADD else (a.value - b.value) % p
        if a.den_one and b.den_one:
            return _Slot(value, state.key(op, a.key, b.key), max(a.num_degree, b.num_degree), 0,
                         _log2_add(a.num_height, b.num_height), 0.0, True)  # fmt: skip
        return _Slot(value, state.key(op, a.key, b.key),
                     max(a.num_degree + b.den_degree, b.num_degree + a.den_degree), a.den_degree + b.den_degree,
                     _log2_add(a.num_height + b.den_height, b.num_height + a.den_height),
                     a.den_height + b.den_height, False)  # fmt: skip
    if op == ca.OP_MUL:
        return _product(a, b, a.value * b.value % p, state.key(op, a.key, b.key))
    if op == ca.OP_SQ:
        return _product(a, a, a.value * a.value % p, state.key(ca.OP_MUL, a.key, a.key))
    if op == ca.OP_TWICE:
        two = _constant(2.0, p, state)
        return _product(two, a, 2 * a.value % p, state.key(ca.OP_MUL, two.key, a.key))
    if op == ca.OP_NEG:
        return _negation(a, state)
    if op in (ca.OP_DIV, ca.OP_INV):
        if op == ca.OP_INV:
            a, b = _constant(1.0, p, state), a
        if b.value == 0:
            raise ZeroDivision
        state.divisor_degree += b.num_degree + b.den_degree
        return _Slot(a.value * pow(b.value, -1, p) % p, state.key(ca.OP_DIV, a.key, b.key),
                     a.num_degree + b.den_degree, a.den_degree + b.num_degree, a.num_height + b.den_height,
                     a.den_height + b.num_height, False)  # fmt: skip
    if op in (ca.OP_SIN, ca.OP_COS):
        return _half_angle(op, a, state)
    if op in _FREE:
        return _free(op, a, b, state)
    return _branch(op, a, b, decision, state)


def _product(a: _Slot, b: _Slot, value: int, key: int) -> _Slot:
    return _Slot(value, key, a.num_degree + b.num_degree, a.den_degree + b.den_degree,
                 a.num_height + b.num_height, a.den_height + b.den_height, a.den_one and b.den_one)  # fmt: skip


def _negation(a: _Slot, state: _Pass) -> _Slot:
    return _Slot(-a.value % state.prime, state.key(ca.OP_NEG, a.key), a.num_degree, a.den_degree,
                 a.num_height, a.den_height, a.den_one)  # fmt: skip


def _half_angle(op: int, a: _Slot, state: _Pass) -> _Slot:
    """sin x = 2t/(1+t^2), cos x = (1-t^2)/(1+t^2), one fresh t per argument x."""
    p = state.prime
    state.substitutions.add("sin/cos (tangent half-angle)")
    state.trig_arguments.add(a.key)
    t = state.fresh.setdefault(("tan_half", a.key), state.draw())
    denominator = (1 + t * t) % p
    if denominator == 0:
        raise ZeroDivision
    state.divisor_degree += 2
    inverse = pow(denominator, -1, p)
    if op == ca.OP_SIN:
        return _Slot(2 * t * inverse % p, state.key(op, a.key), 1, 2, 1.0, 1.0, False)
    return _Slot((1 - t * t) * inverse % p, state.key(op, a.key), 2, 2, 1.0, 1.0, False)


def _free(op: int, a: _Slot, b: _Slot | None, state: _Pass) -> _Slot:
    """A transcendental node becomes a fresh variable, one per distinct argument."""
    state.substitutions.add(_FREE[op])
    state.faithful = False
    key = state.key(op, a.key, b.key if b is not None else None)
    return _Slot(state.fresh.setdefault(("free", key), state.draw()), key, 1, 0, 0.0, 0.0, True)


def _harmless_tie(op: int, a: _Slot, b: _Slot | None) -> bool:
    """An fmax/fmin whose two arguments are equal here: either branch gives the same value."""
    return op in (ca.OP_FMAX, ca.OP_FMIN) and a.value == b.value


def _branch(op: int, a: _Slot, b: _Slot | None, branch: tuple, state: _Pass) -> _Slot:
    """A piecewise node takes the branch the floating-point sample point takes."""
    if op in _SELECTIONS:
        return _selection(op, a, b, state)
    state.substitutions.add("branches of fmax/fmin/fabs/sign/comparisons")
    decision, _ = branch
    if op in (ca.OP_FMAX, ca.OP_FMIN):
        return a if decision else b
    if op == ca.OP_FABS:
        return a if decision else _negation(a, state)
    # comparisons and sign: the value at the sample point, a constant on its branch
    return _constant(float(decision), state.prime, state)


def _selection(op: int, a: _Slot, b: _Slot | None, state: _Pass) -> _Slot:
    """if_else and logic on conditions already fixed to 0 or 1 by their comparisons."""
    for condition in (a, b) if op in (ca.OP_AND, ca.OP_OR) else (a,):
        if condition.num_degree or condition.den_degree or condition.value not in (0, 1):
            raise NotRational(f"{_name(op)} on a condition that is not a comparison")
    if op == ca.OP_IF_ELSE_ZERO:
        return b if a.value else _constant(0.0, state.prime, state)
    if op == ca.OP_NOT:
        truth = not a.value
    elif op == ca.OP_AND:
        truth = bool(a.value and b.value)
    else:
        truth = bool(a.value or b.value)
    return _constant(float(truth), state.prime, state)


_NAMES = {getattr(ca, n): n[3:].lower() for n in dir(ca) if n.startswith("OP_")}
_PIECEWISE = {ca.OP_FMAX, ca.OP_FMIN, ca.OP_FABS, ca.OP_SIGN, *_COMPARISONS}  # branch from the sample
_SELECTIONS = {ca.OP_IF_ELSE_ZERO, ca.OP_NOT, ca.OP_AND, ca.OP_OR}  # computed from fixed conditions
_BY_ARGUMENTS = {ca.OP_FMAX, ca.OP_FMIN, ca.OP_FABS}  # _choices reads their arguments only, not their value
_KNOWN = {ca.OP_ADD, ca.OP_SUB, ca.OP_MUL, ca.OP_SQ, ca.OP_TWICE, ca.OP_NEG, ca.OP_DIV, ca.OP_INV,
          ca.OP_SIN, ca.OP_COS, *_FREE, *_PIECEWISE, *_SELECTIONS}  # fmt: skip


def _name(op: int) -> str:
    return _NAMES.get(op, str(op))


# -- random primes ----------------------------------------------------------------------

_WITNESSES = (2, 3, 5, 7, 11, 13, 17, 19, 23, 29, 31, 37)  # deterministic for n < 3.3e24


_SMALL_PRIMES = tuple(q for q in range(2, 1000) if all(q % f for f in range(2, math.isqrt(q) + 1)))
_PRIMORIAL = math.prod(_SMALL_PRIMES)  # one gcd stands for trial division by every prime below 1000


def is_prime(n: int) -> bool:
    """Deterministic Miller-Rabin for n < 3.3e24 (trial division by the primes below 1000 first)."""
    if n < 1000:
        return n in _SMALL_PRIMES
    if math.gcd(n, _PRIMORIAL) != 1:
        return False
    d, r = n - 1, 0
    while d % 2 == 0:
        d, r = d // 2, r + 1
    for a in _WITNESSES:
        x = pow(a, d, n)
        if x in (1, n - 1):
            continue
        for _ in range(r - 1):
            x = x * x % n
            if x == n - 1:
                break
        else:
            return False
    return True


def random_prime(rng: random.Random) -> int:
    """A prime drawn uniformly from [2^61, 2^62)."""
    while True:
        candidate = rng.randrange(2**PRIME_BITS, 2 ** (PRIME_BITS + 1)) | 1
        if is_prime(candidate):
            return candidate


def describe(verdict: Verdict) -> str:
    """One line for proof.md: how the identity was decided, with its bound."""
    via = f"; rational via {', '.join(verdict.substitutions)}" if verdict.substitutions else ""
    if verdict.fixed:
        via += f"; at the sampled (nominal) values of {', '.join(verdict.fixed)}"
    if verdict.kind == "refuted":
        return f"exact refutation over F_p ({verdict.witness}){via}"
    where = f" on each of {verdict.branches} branch pattern(s) the samples reach" if verdict.kind == "branches" else ""
    return (
        f"exact randomized over F_p{where}: {verdict.points} points, degree <= {verdict.degree}, "
        f"P(false holds) < 2^{math.ceil(verdict.log2_bound)}{via}"
    )


# -- rigorous refutation at a floating-point point -----------------------------------------

_WIDEN_ULPS = 4  # libm's tanh/sin/cos/exp are taken to be within 4 ulp (glibc: <= 2)


def refute_by_intervals(function: ca.Function, sample: list[np.ndarray]) -> str:
    """An enclosure of the residual at ``sample`` that excludes 0, as text ("" if none).

    Interval arithmetic with outward rounding: a nonzero enclosure proves the residual is
    nonzero at that point, whatever the floating-point rounding (an exact refutation).
    """
    residual = ca.Function("residual", function.sx_in(), [function.call(function.sx_in())[0]])
    try:
        program = _compile(residual)
    except NotRational:
        return ""
    flat = [float(v) for i in range(residual.n_in()) for v in np.ravel(np.asarray(sample[i], dtype=float))]
    offsets = np.cumsum([0] + [residual.numel_in(i) for i in range(residual.n_in())])
    work: list[tuple[float, float] | None] = [None] * len(program.ops)
    try:
        for k, (op, args, extra) in enumerate(program.ops):
            if op == ca.OP_INPUT:
                value = flat[offsets[extra[0]] + extra[1]]
                work[k] = (value, value)
            elif op == ca.OP_CONST:
                work[k] = (float(extra), float(extra))
            elif op == ca.OP_OUTPUT:
                lo, hi = work[args[0]]
                if lo > 0 or hi < 0:
                    return f"residual element {extra} lies in [{lo:.6g}, {hi:.6g}] (interval arithmetic), so nonzero"
            else:
                work[k] = _interval(op, *(work[a] for a in args))
    except (ArithmeticError, ValueError):
        return ""
    return ""


def _down(x: float, ulps: int = 1) -> float:
    for _ in range(ulps):
        x = math.nextafter(x, -math.inf)
    return x


def _up(x: float, ulps: int = 1) -> float:
    for _ in range(ulps):
        x = math.nextafter(x, math.inf)
    return x


def _interval(op: int, a: tuple[float, float], b: tuple[float, float] | None = None) -> tuple[float, float]:
    """One operation on intervals, rounded outward; ArithmeticError where it is undefined."""
    if op == ca.OP_ADD:
        return _down(a[0] + b[0]), _up(a[1] + b[1])
    if op == ca.OP_SUB:
        return _down(a[0] - b[1]), _up(a[1] - b[0])
    if op in (ca.OP_MUL, ca.OP_SQ, ca.OP_TWICE):
        b = a if op == ca.OP_SQ else (2.0, 2.0) if op == ca.OP_TWICE else b
        products = [x * y for x in a for y in b]
        lo, hi = _down(min(products)), _up(max(products))
        return (max(lo, 0.0), hi) if op == ca.OP_SQ else (lo, hi)
    if op == ca.OP_NEG:
        return -a[1], -a[0]
    if op in (ca.OP_DIV, ca.OP_INV):
        a, b = ((1.0, 1.0), a) if op == ca.OP_INV else (a, b)
        if b[0] <= 0 <= b[1]:
            raise ArithmeticError("divisor interval contains 0")
        quotients = [x / y for x in a for y in b]
        return _down(min(quotients)), _up(max(quotients))
    if op == ca.OP_SQRT:
        if a[0] < 0:
            raise ArithmeticError("sqrt of an interval reaching below 0")
        return _down(math.sqrt(a[0])), _up(math.sqrt(a[1]))
    if op in (ca.OP_TANH, ca.OP_EXP):  # monotone increasing
        f = math.tanh if op == ca.OP_TANH else math.exp
        return _down(f(a[0]), _WIDEN_ULPS), _up(f(a[1]), _WIDEN_ULPS)
    if op in (ca.OP_SIN, ca.OP_COS):
        if a[1] - a[0] > 1e-3:
            raise ArithmeticError("wide angle interval")
        f = math.sin if op == ca.OP_SIN else math.cos
        values = (f(a[0]), f(a[1]))  # monotone on an interval this narrow unless at an extremum
        lo, hi = _down(min(values), _WIDEN_ULPS), _up(max(values), _WIDEN_ULPS)
        if math.cos(a[0] if op == ca.OP_SIN else a[0] - math.pi / 2) * math.cos(
                a[1] if op == ca.OP_SIN else a[1] - math.pi / 2) <= 0:  # fmt: skip
            raise ArithmeticError("angle interval around an extremum")
        return lo, hi
    if op == ca.OP_FMAX:
        return max(a[0], b[0]), max(a[1], b[1])
    if op == ca.OP_FMIN:
        return min(a[0], b[0]), min(a[1], b[1])
    if op == ca.OP_FABS:
        if a[0] >= 0:
            return a
        if a[1] <= 0:
            return -a[1], -a[0]
        return 0.0, max(-a[0], a[1])
    if op == ca.OP_SIGN:
        if a[0] > 0 or a[1] < 0:
            s = 1.0 if a[0] > 0 else -1.0
            return s, s
        if a[0] == a[1] == 0:
            return 0.0, 0.0
        raise ArithmeticError("sign of an interval containing 0")
    if op in _COMPARISONS or op in (ca.OP_NOT, ca.OP_AND, ca.OP_OR, ca.OP_IF_ELSE_ZERO):
        return _interval_logic(op, a, b)
    raise ArithmeticError(f"no interval rule for {_name(op)}")


def _interval_logic(op: int, a: tuple[float, float], b: tuple[float, float] | None) -> tuple[float, float]:
    if op in _COMPARISONS:
        if op == ca.OP_LT:
            truth = True if a[1] < b[0] else False if a[0] >= b[1] else None
        elif op == ca.OP_LE:
            truth = True if a[1] <= b[0] else False if a[0] > b[1] else None
        elif op == ca.OP_EQ:
            truth = True if a[0] == a[1] == b[0] == b[1] else False if a[1] < b[0] or b[1] < a[0] else None
        else:
            truth = False if a[0] == a[1] == b[0] == b[1] else True if a[1] < b[0] or b[1] < a[0] else None
        if truth is None:
            raise ArithmeticError("comparison undecided on these intervals")
        return (1.0, 1.0) if truth else (0.0, 0.0)
    for condition in (a, b) if op in (ca.OP_AND, ca.OP_OR) else (a,):
        if condition[0] != condition[1]:
            raise ArithmeticError("condition not fixed")
    if op == ca.OP_IF_ELSE_ZERO:
        return b if a[0] else (0.0, 0.0)
    if op == ca.OP_NOT:
        truth = not a[0]
    elif op == ca.OP_AND:
        truth = bool(a[0]) and bool(b[0])
    else:
        truth = bool(a[0]) or bool(b[0])
    return (1.0, 1.0) if truth else (0.0, 0.0)
