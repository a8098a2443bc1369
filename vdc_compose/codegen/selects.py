"""CasADi's ``if_else`` as one C select instead of two masked halves and a sum.

An SX ``if_else(c, a, b)`` is ``if_else_zero(c, a) + if_else_zero(!c, b)``, which CasADi
writes as ``t=(c?a:0); n=(!c); u=(n?b:0); r=(t+u);``: four operations where C's
``r=(c?a:b)`` is one. The projection clamp ``if_else(x < lo, lo, if_else(hi < x, hi, x))``
(kinds/adaptation.py) then becomes ``(x<lo?lo:x)`` and ``(hi<y?hi:y)``, two compare-selects
that gcc emits as ``maxsd``/``minsd`` (which return their second operand for a NaN, so a NaN
passes through as before). The values are the same for every input, NaN and infinities
included; only the sign of a zero result may differ (``0 + -0`` is ``+0``).

The rewrite works on each kernel's straight-line body: every temporary is renamed to a
value of its own (single assignment), the pattern is replaced where its intermediate values
have no other use, dead values are dropped, and the values are mapped back onto as few
``aNN`` temporaries as CasADi's own allocation would use. A body with any other line shape
is left as it was.
"""

from __future__ import annotations

import re

_FUNCTION = re.compile(r"^(static int casadi_f\d+\(const casadi_real\*\* arg, [^\n]*\{\n)(.*?)(^\}\n)", re.S | re.M)
_DECLARATION = re.compile(r"^  casadi_real a\d+(?:, a\d+)*;\n", re.M)
_ASSIGN = re.compile(r"^  (a\d+|res\[\d+\]\[\d+\])=(.*);$")
_VAR = re.compile(r"\ba\d+\b")
_SELECT_ZERO = re.compile(r"^\((v\d+)\?(v\d+):0\)$")
_NOT = re.compile(r"^\(!(v\d+)\)$")
_SUM = re.compile(r"^\((v\d+)\+(v\d+)\)$")
_COMPARE = re.compile(r"^\(v\d+(?:<|<=)v\d+\)$")
_VALUE = re.compile(r"\bv\d+\b")


def fuse_selects(source: str) -> str:
    """``source`` (a CasADi C file) with every kernel's ``if_else`` written as C selects."""
    return _FUNCTION.sub(lambda m: m.group(1) + _rewrite_body(m.group(2)) + m.group(3), source)


def _rewrite_body(body: str) -> str:
    if "?" not in body:
        return body
    lines = body.splitlines(keepends=True)
    head, code, tail = [], [], []
    for line in lines:
        if line.startswith("  (void)") and not code:
            head.append(line)
        elif _DECLARATION.match(line) and not code:
            continue  # rewritten below
        elif line == "  return 0;\n":
            tail.append(line)
        elif tail:
            return body  # anything after the return: not the expected shape
        else:
            code.append(line.rstrip("\n"))
    # single assignment: every definition of a temporary gets a value name of its own
    current: dict[str, str] = {}
    defs: list[tuple[str, str]] = []  # (value name or res[..][..], expression in value names)
    for line in code:
        match = _ASSIGN.match(line)
        if match is None:
            return body
        target, expression = match.groups()
        expression = _VAR.sub(lambda m: current.get(m.group(0), "UNDEFINED"), expression)
        if "UNDEFINED" in expression:
            return body  # a temporary read before any assignment: not CasADi's shape
        if target.startswith("res["):
            defs.append((target, expression))
        else:
            value = f"v{len(defs)}"
            current[target] = value
            defs.append((value, expression))
    expressions = dict(defs)
    if not _fuse(defs, expressions):
        return body
    return "".join(head) + _allocate(defs, expressions) + "".join(tail)


def _uses(expressions: dict[str, str]) -> dict[str, int]:
    count: dict[str, int] = {}
    for expression in expressions.values():
        for value in _VALUE.findall(expression):
            count[value] = count.get(value, 0) + 1
    return count


def _fuse(defs: list[tuple[str, str]], expressions: dict[str, str]) -> bool:
    """Rewrite ``(c?a:0) + (!c?b:0)`` into ``(c?a:b)`` in place; inline a single-use
    comparison into its select. Returns whether anything changed."""
    changed = False
    uses = _uses(expressions)
    for target, _ in defs:
        if target.startswith("res["):
            continue
        total = _SUM.match(expressions[target])
        if total is None:
            continue
        halves = [_SELECT_ZERO.match(expressions.get(v, "")) for v in total.groups()]
        if None in halves or any(uses.get(v, 0) != 1 for v in total.groups()):
            continue
        (c1, a), (c2, b) = halves[0].groups(), halves[1].groups()
        for cond, first, negated, second in ((c1, a, c2, b), (c2, b, c1, a)):
            inverse = _NOT.match(expressions.get(negated, ""))
            if inverse is not None and inverse.group(1) == cond and uses.get(negated, 0) == 1:
                expressions[target] = f"({cond}?{first}:{second})"
                for dead in total.groups():
                    del expressions[dead]
                del expressions[negated]
                uses[cond] -= 1  # read by the select only, no longer by the negation
                changed = True
                break
    if not changed:
        return False
    for target, _ in defs:  # a comparison read only by one select goes into it
        select = re.match(r"^\((v\d+)\?(v\d+):(v\d+)\)$", expressions.get(target, ""))
        if select is None:
            continue
        cond = select.group(1)
        if uses.get(cond, 0) == 1 and _COMPARE.match(expressions.get(cond, "")):
            expressions[target] = f"({expressions[cond][1:-1]}?{select.group(2)}:{select.group(3)})"
            del expressions[cond]
    return True


def _allocate(defs: list[tuple[str, str]], expressions: dict[str, str]) -> str:
    """The live definitions as C, each value in the lowest temporary free at its definition."""
    live = [(t, expressions[t]) for t, _ in defs if t in expressions]
    last_use: dict[str, int] = {}
    for index, (_, expression) in enumerate(live):
        for value in _VALUE.findall(expression):
            last_use[value] = index
    free: list[int] = []
    assigned: dict[str, int] = {}
    width = 0
    out = []
    for index, (target, expression) in enumerate(live):
        operands = set(_VALUE.findall(expression))
        text = _VALUE.sub(lambda m: f"a@{assigned[m.group(0)]}@", expression)
        for value in operands:  # operands whose last read is here free their temporary
            if last_use.get(value) == index:
                free.append(assigned[value])
        if target.startswith("res["):
            out.append((target, text))
            continue
        if target not in last_use:
            continue  # never read (cannot happen for CasADi's own code; kept safe)
        free.sort()
        slot = free.pop(0) if free else width
        width = max(width, slot + 1)
        assigned[target] = slot
        out.append((f"a@{slot}@", text))
    digits = max(1, len(str(width - 1)))
    slot_name = re.compile(r"a@(\d+)@")

    def named(text: str) -> str:
        return slot_name.sub(lambda m: f"a{int(m.group(1)):0{digits}d}", text)

    lines = [f"  {named(target)}={named(text)};\n" for target, text in out]
    names = [f"a{i:0{digits}d}" for i in range(width)]
    declaration = "".join(f"  casadi_real {', '.join(names[i : i + 12])};\n" for i in range(0, len(names), 12))
    return declaration + "".join(lines)
