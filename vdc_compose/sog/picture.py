"""The SOG as a picture: Graphviz DOT text, or a self-contained SVG (no Graphviz needed).

The SVG lays the tree out in layers from the base (top) to the leaves; actuators sit
beside the link they drive. Edges point from the driving to the driven side.
"""

from __future__ import annotations

from html import escape

from vdc_compose.kinds.registry import kind_of_node
from vdc_compose.sog.graph import SOG


def _style(node) -> tuple[str, str]:
    """Fill colour and Graphviz shape of a node: its kind's ``picture``."""
    return kind_of_node(node).picture


def to_dot(sog: SOG) -> str:
    lines = [f'digraph "{sog.variant.name}" {{', "  rankdir=TB;", '  node [fontname="Helvetica"];']
    for node in sog.nodes:
        color, shape = _style(node)
        label = f"{node.name}\\n({node.kind})"
        lines.append(f'  "{node.name}" [label="{label}", shape={shape}, style=filled, fillcolor="{color}"];')
    for cut in sog.cuts:
        style = "solid" if cut.kind == "vcp" else "dashed"
        lines.append(f'  "{cut.driving}" -> "{cut.driven}" [label="{cut.frame}", style={style}];')
    lines.append("}")
    return "\n".join(lines) + "\n"


def _layout(sog: SOG) -> dict[str, tuple[float, float]]:
    depth = {sog.root: 0}
    for link in sog.links_root_to_leaf():
        depth[link.name] = depth[link.parent] + 1
    tool = sog.variant.tool
    if tool is not None:
        depth[tool.name] = depth[tool.parent] + 1
    for cut in sog.cuts:  # an environment sits below the body that drives it
        if sog.node(cut.driven).kind == "environment":
            depth[cut.driven] = depth[cut.driving] + 1
    rows: dict[int, list[str]] = {}
    for name, d in depth.items():
        rows.setdefault(d, []).append(name)
    pos: dict[str, tuple[float, float]] = {}
    for d, names in rows.items():
        for i, name in enumerate(names):
            pos[name] = (120 + 260 * i, 60 + 110 * d)
    for node in sog.nodes:
        if node.kind == "actuator":
            link = sog.link_of_joint(node.model.joint)
            x, y = pos[link.name]
            pos[node.name] = (x + 230, y)
    return pos


def to_svg(sog: SOG) -> str:
    pos = _layout(sog)
    width = int(max(x for x, _ in pos.values()) + 140)
    height = int(max(y for _, y in pos.values()) + 70)
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{width}" height="{height}" '
        f'viewBox="0 0 {width} {height}" font-family="Helvetica, Arial, sans-serif" font-size="12">',
        f"<title>SOG of {escape(sog.variant.name)}</title>",
        '<defs><marker id="arrow" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="8" '
        'markerHeight="8" orient="auto-start-reverse"><path d="M 0 0 L 10 5 L 0 10 z"/></marker></defs>',
    ]
    for cut in sog.cuts:
        (x1, y1), (x2, y2) = pos[cut.driving], pos[cut.driven]
        if cut.kind == "vcp":
            y1, y2 = y1 + 20, y2 - 20
            dash = ""
        else:
            x1, x2 = x1 - 85, x2 + 85
            dash = ' stroke-dasharray="5,4"'
        out.append(
            f'<line x1="{x1}" y1="{y1}" x2="{x2}" y2="{y2}" stroke="black"{dash} marker-end="url(#arrow)"/>'
        )
        out.append(
            f'<text x="{(x1 + x2) / 2 + 6}" y="{(y1 + y2) / 2 - 4}" fill="#444">{escape(cut.frame)}</text>'
        )
    for node in sog.nodes:
        x, y = pos[node.name]
        color, shape = _style(node)
        if shape == "ellipse":
            out.append(f'<ellipse cx="{x}" cy="{y}" rx="85" ry="20" fill="{color}" stroke="black"/>')
        else:
            out.append(
                f'<rect x="{x - 85}" y="{y - 20}" width="170" height="40" rx="4" fill="{color}" stroke="black"/>'
            )
        out.append(f'<text x="{x}" y="{y - 2}" text-anchor="middle">{escape(node.name)}</text>')
        out.append(
            f'<text x="{x}" y="{y + 13}" text-anchor="middle" font-size="10" fill="#555">'
            f"{escape(node.kind)}</text>"
        )
    out.append("</svg>")
    return "\n".join(out) + "\n"
