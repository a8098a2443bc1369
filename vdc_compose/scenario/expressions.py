"""Acceptance expressions: comparisons and arithmetic over metric names, nothing else.

``vdc.rmse_deg.lift < 0.5 * p_baseline.rmse_deg.lift`` reads the metrics of a result; a
dotted name is a metric key either as written or run first (``<run>.<metric>.<joint>`` for
the stored ``<metric>.<run>.<joint>``). Parsed with ``ast`` and evaluated by a walker that
knows numbers, names, + - * /, unary minus, abs/min/max, comparisons and and/or/not: no
attribute access, no calls of anything else, no Python evaluation.
"""

from __future__ import annotations

import ast
import math
import operator
import re

BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv}
COMPARE = {ast.Lt: operator.lt, ast.LtE: operator.le, ast.Gt: operator.gt, ast.GtE: operator.ge,
           ast.Eq: operator.eq, ast.NotEq: operator.ne}  # fmt: skip
FUNCTIONS = {"abs": abs, "min": min, "max": max}


# a dotted metric name; its parts may be Python keywords (a joint named ``raise`` or ``lambda``)
DOTTED = re.compile(r"(?<![\w.])[A-Za-z_]\w*(?:\.[A-Za-z_]\w*)+")


class ExpressionError(ValueError):
    """An acceptance expression that is not well formed, or names a metric the result lacks."""


class _Restore(ast.NodeTransformer):
    """Puts the dotted metric names back in place of their placeholders (one Name each)."""

    def __init__(self, names: dict[str, str]):
        self.names = names

    def visit_Name(self, node: ast.Name) -> ast.Name:
        return ast.copy_location(ast.Name(id=self.names.get(node.id, node.id), ctx=node.ctx), node)


def parse(text: str) -> ast.Expression:
    """The checked syntax tree of an acceptance expression."""
    names: dict[str, str] = {}

    def placeholder(match: re.Match) -> str:
        key = f"_metric_{len(names)}_"
        names[key] = match.group(0)
        return key

    try:
        tree = ast.parse(DOTTED.sub(placeholder, text), mode="eval")
    except SyntaxError as error:
        raise ExpressionError(f"not an expression: {error.msg} in '{text}'") from None
    tree = _Restore(names).visit(tree)
    for node in ast.walk(tree):
        allowed = (ast.Expression, ast.BoolOp, ast.And, ast.Or, ast.UnaryOp, ast.Not, ast.USub, ast.UAdd,
                   ast.BinOp, ast.Compare, ast.Constant, ast.Name, ast.Attribute, ast.Load, ast.Call,
                   *BINARY, *COMPARE)  # fmt: skip
        if not isinstance(node, allowed):
            raise ExpressionError(f"'{text}': {type(node).__name__} is not allowed (numbers, metric names, "
                                  "+ - * /, comparisons, and/or/not, abs/min/max)")  # fmt: skip
        if isinstance(node, ast.Constant) and not isinstance(node.value, int | float):
            raise ExpressionError(f"'{text}': only numbers may be written as constants")
        if isinstance(node, ast.Call) and not (isinstance(node.func, ast.Name) and node.func.id in FUNCTIONS):
            raise ExpressionError(f"'{text}': only abs, min and max may be called")
    return tree


def dotted(node: ast.AST) -> str | None:
    """``a.b.c`` of a name or attribute chain."""
    if isinstance(node, ast.Name):
        return node.id
    if isinstance(node, ast.Attribute):
        head = dotted(node.value)
        return None if head is None else f"{head}.{node.attr}"
    return None


def lookup(name: str, metrics: dict[str, float]) -> float:
    """The metric a dotted name means: as written, or with its first two parts swapped."""
    parts = name.split(".")
    candidates = [name] + ([".".join([parts[1], parts[0], *parts[2:]])] if len(parts) >= 2 else [])
    for key in candidates:
        if key in metrics:
            return metrics[key]
    close = sorted(k for k in metrics if k.split(".")[0] in (parts[0], parts[-1]) or parts[-1] in k)[:6]
    hint = f"; metrics like it: {', '.join(close)}" if close else ""
    raise ExpressionError(f"no metric '{name}' in this result{hint}")


def evaluate(text: str, metrics: dict[str, float]) -> bool:
    """True when the expression holds for ``metrics`` (a NaN comparison is False)."""
    return bool(_value(parse(text).body, metrics))


def _value(node: ast.AST, metrics: dict[str, float]):
    name = dotted(node)
    if name is not None and not (isinstance(node, ast.Name) and node.id in FUNCTIONS):
        value = lookup(name, metrics)
        return math.nan if value is None else float(value)
    if isinstance(node, ast.Constant):
        return float(node.value)
    if isinstance(node, ast.UnaryOp):
        operand = _value(node.operand, metrics)
        return (
            (not operand) if isinstance(node.op, ast.Not) else (-operand if isinstance(node.op, ast.USub) else operand)
        )
    if isinstance(node, ast.BinOp):
        left, right = _value(node.left, metrics), _value(node.right, metrics)
        if isinstance(node.op, ast.Div) and right == 0:
            return math.inf if left > 0 else (-math.inf if left < 0 else math.nan)
        return BINARY[type(node.op)](left, right)
    if isinstance(node, ast.BoolOp):
        values = [_value(v, metrics) for v in node.values]
        return all(values) if isinstance(node.op, ast.And) else any(values)
    if isinstance(node, ast.Compare):
        left = _value(node.left, metrics)
        for op, right_node in zip(node.ops, node.comparators):
            right = _value(right_node, metrics)
            if not COMPARE[type(op)](left, right):
                return False
            left = right
        return True
    if isinstance(node, ast.Call):
        return FUNCTIONS[node.func.id](*(_value(a, metrics) for a in node.args))
    raise ExpressionError(f"cannot evaluate {type(node).__name__}")
