"""The SOG as a picture: Graphviz DOT text, a self-contained SVG, or PNG/PDF (matplotlib).

One layout serves every format: bodies in rows from the base (top) to the leaves, each
subtree in a horizontal span of its own (so branches never overlap), actuators beside the
body they drive, environments below theirs. VCP edges run as elbows from the driving body
down to the driven one with the frame label beside the last segment; actuator ports run
horizontally with the label in the gap above the arrow. A legend explains the styles.
The layout computes every text box, so tests can check that no label is hidden.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from vdc_compose.escaping import dot_string, xml_text
from vdc_compose.kinds.registry import KINDS, kind_of_node
from vdc_compose.sog.graph import SOG, Node

FONT_PX = 12.0
SMALL_PX = 10.0
BOX_H = 40.0
ELLIPSE_H = 48.0
ROW_GAP = 74.0  # vertical space between rows: the VCP elbow and its label
SIBLING_GAP = 36.0
MARGIN = 24.0

# fill colour, shape, border dash, legend text: by the role a node plays in the graph (each
# kind's ``pictures``, kinds/protocol.py)
STYLE = {role: style for kind in KINDS for role, style in kind.pictures.items()}


def text_width(text: str, px: float = FONT_PX) -> float:
    """A conservative width estimate of sans-serif text (wider than Helvetica and DejaVu)."""
    return 0.64 * px * len(text)


@dataclass(frozen=True)
class TextBox:
    x: float  # left
    y: float  # baseline
    text: str
    px: float = FONT_PX
    color: str = "black"

    @property
    def extent(self) -> tuple[float, float, float, float]:
        """(left, top, right, bottom) of the estimated glyph box."""
        return (self.x, self.y - 0.8 * self.px, self.x + text_width(self.text, self.px), self.y + 0.25 * self.px)


@dataclass(frozen=True)
class Shape:
    name: str
    role: str
    cx: float
    cy: float
    w: float
    h: float
    labels: tuple[TextBox, ...]

    @property
    def extent(self) -> tuple[float, float, float, float]:
        return (self.cx - self.w / 2, self.cy - self.h / 2, self.cx + self.w / 2, self.cy + self.h / 2)


@dataclass(frozen=True)
class Edge:
    points: tuple[tuple[float, float], ...]
    dashed: bool
    label: TextBox


@dataclass
class Picture:
    title: str
    width: float = 0.0
    height: float = 0.0
    shapes: list[Shape] = field(default_factory=list)
    edges: list[Edge] = field(default_factory=list)
    legend: list[tuple[str, Shape | Edge | None, TextBox]] = field(default_factory=list)

    def texts(self) -> list[TextBox]:
        return [
            *(t for s in self.shapes for t in s.labels),
            *(e.label for e in self.edges),
            *(t for _, _, t in self.legend),
        ]


def role(sog: SOG, node: Node) -> str:
    """The node's role in the picture: as its kind tells it (passive links apart), else its SOG kind."""
    kind = kind_of_node(node)
    return kind.picture_role(node) if kind.picture_role is not None else node.kind


def _subtitle(sog: SOG, node: Node) -> str:
    kind = getattr(node.model, "kind", None)
    if node.kind == "actuator" and isinstance(kind, str):
        return kind.replace("_", " ")
    if kind_of_node(node).role == "link":
        joint = node.model.joint
        return f"{'passive ' if getattr(joint, 'passive', False) else ''}{joint.type} joint {joint.name}"
    return STYLE[role(sog, node)][3]


def _shape_size(sog: SOG, node: Node) -> tuple[float, float]:
    name_half = text_width(node.name) / 2 + 6
    sub_half = text_width(_subtitle(sog, node), SMALL_PX) / 2 + 6
    if STYLE[role(sog, node)][1] == "ellipse":
        # every corner of both labels inside the ellipse: the name reaches 11.6 px above the
        # centre, the subtitle 15.5 px below it (baselines at -2 and +13)
        ry = ELLIPSE_H / 2
        half = max(name_half / (1 - (11.6 / ry) ** 2) ** 0.5, sub_half / (1 - (15.5 / ry) ** 2) ** 0.5)
        return max(2 * half, 90.0), ELLIPSE_H
    return max(2 * max(name_half, sub_half) + 12, 90.0), BOX_H


def layout(sog: SOG) -> Picture:
    """Place every shape, edge and label of the SOG (pixel units, y downwards)."""
    children: dict[str, list[str]] = {}
    actuator_of: dict[str, tuple[str, str]] = {}  # driven body -> (actuator, port label)
    vcp_label: dict[str, str] = {}
    for cut in sog.cuts:
        if cut.kind == "port":
            actuator_of[cut.driven] = (cut.driving, cut.frame)
        else:
            children.setdefault(cut.driving, []).append(cut.driven)
            vcp_label[cut.driven] = cut.frame
    size = {node.name: _shape_size(sog, node) for node in sog.nodes}

    def port_gap(body: str) -> float:
        return text_width(actuator_of[body][1]) + 20 if body in actuator_of else 0.0

    def unit_extent(body: str) -> tuple[float, float]:
        """Space left and right of the body's centre that its row needs (itself, its actuator, its label)."""
        half = size[body][0] / 2
        right = half
        if body in actuator_of:
            right = half + port_gap(body) + size[actuator_of[body][0]][0]
        if body in vcp_label:
            right = max(right, 6 + text_width(vcp_label[body]) + 4)
        return half, right

    offsets: dict[str, list[float]] = {}  # each child's centre relative to its parent's

    def measure(body: str) -> tuple[float, float]:
        """Extent of the body's subtree left and right of the body's centre (a tidy tree)."""
        left, right = unit_extent(body)
        kids = children.get(body, [])
        if not kids:
            return left, right
        extents = [measure(k) for k in kids]
        centres = [0.0]
        for (_, r_prev), (l_next, _) in zip(extents, extents[1:]):
            centres.append(centres[-1] + r_prev + SIBLING_GAP + l_next)
        middle = (centres[0] + centres[-1]) / 2
        offsets[body] = [c - middle for c in centres]
        return max(left, middle + extents[0][0]), max(right, centres[-1] + extents[-1][1] - middle)

    centre: dict[str, tuple[float, float]] = {}

    def place(body: str, cx: float, depth: int) -> None:
        centre[body] = (cx, MARGIN + 10 + BOX_H / 2 + depth * (BOX_H + ROW_GAP))
        for kid, offset in zip(children.get(body, []), offsets.get(body, [])):
            place(kid, cx + offset, depth + 1)

    place(sog.root, MARGIN + measure(sog.root)[0], 0)
    for body, (actuator, _) in actuator_of.items():
        cx, cy = centre[body]
        centre[actuator] = (cx + size[body][0] / 2 + port_gap(body) + size[actuator][0] / 2, cy)

    picture = Picture(title=f"SOG of {sog.variant.name}")
    for node in sog.nodes:
        cx, cy = centre[node.name]
        w, h = size[node.name]
        sub = _subtitle(sog, node)
        labels = (
            TextBox(cx - text_width(node.name) / 2, cy - 2, node.name),
            TextBox(cx - text_width(sub, SMALL_PX) / 2, cy + 13, sub, SMALL_PX, "#444444"),
        )
        picture.shapes.append(Shape(node.name, role(sog, node), cx, cy, w, h, labels))
    for cut in sog.cuts:
        (x1, y1), (x2, y2) = centre[cut.driving], centre[cut.driven]
        if cut.kind == "port":
            start, end = x1 - size[cut.driving][0] / 2, x2 + size[cut.driven][0] / 2
            gap_centre = (start + end) / 2
            label = TextBox(gap_centre - text_width(cut.frame) / 2, y1 - 7, cut.frame, color="#444444")
            picture.edges.append(Edge(((start, y1), (end, y2)), True, label))
        else:
            top, bottom = y1 + size[cut.driving][1] / 2, y2 - size[cut.driven][1] / 2
            bus = top + 14
            points = ((x1, top), (x1, bus), (x2, bus), (x2, bottom))
            label = TextBox(x2 + 6, bottom - 12, cut.frame, color="#444444")
            picture.edges.append(Edge(points, False, label))
    body_bottom = max(s.cy + s.h / 2 for s in picture.shapes)
    _add_legend(picture, sog, body_bottom + 40)
    extents = [s.extent for s in picture.shapes] + [t.extent for t in picture.texts()]
    picture.width = max(e[2] for e in extents) + MARGIN
    picture.height = max(e[3] for e in extents) + MARGIN
    return picture


def _add_legend(picture: Picture, sog: SOG, top: float) -> None:
    y = top
    picture.legend.append(("heading", None, TextBox(MARGIN, y, "Legend", FONT_PX)))
    y += 22
    for dashed, text in ((False, "virtual cutting point (VCP): driving -> driven body, label = frame"),
                         (True, "actuator power port at a joint: actuator -> driven body")):  # fmt: skip
        edge = Edge(((MARGIN, y - 4), (MARGIN + 44, y - 4)), dashed, TextBox(0, 0, ""))
        picture.legend.append(("edge", edge, TextBox(MARGIN + 54, y, text, SMALL_PX)))
        y += 18
    present = []
    for node in sog.nodes:
        r = role(sog, node)
        if r not in present:
            present.append(r)
    for r in present:
        y += 6
        swatch = Shape(r, r, MARGIN + 22, y - 4, 44, 16, ())
        picture.legend.append(("shape", swatch, TextBox(MARGIN + 54, y, STYLE[r][3], SMALL_PX)))
        y += 16


def to_dot(sog: SOG) -> str:
    """Graphviz DOT text of the SOG (same styles as the SVG)."""
    lines = [f"digraph {dot_string(sog.variant.name)} {{", "  rankdir=TB;", '  node [fontname="Helvetica"];']
    dot_shape = {"box": "box", "ellipse": "ellipse", "octagon": "octagon"}
    for node in sog.nodes:
        r = role(sog, node)
        color, shape, dashed, _ = STYLE[r]
        style = "filled,dashed" if dashed else "filled"
        label = dot_string(f"{node.name}\n({_subtitle(sog, node)})")
        lines.append(
            f'  {dot_string(node.name)} [label={label}, shape={dot_shape[shape]}, style="{style}", '
            f'fillcolor="{color}"];'
        )
    for cut in sog.cuts:
        style = "solid" if cut.kind == "vcp" else "dashed"
        lines.append(f"  {dot_string(cut.driving)} -> {dot_string(cut.driven)} [label={dot_string(cut.frame)}, "
                     f"style={style}];")  # fmt: skip
    lines.append("}")
    return "\n".join(lines) + "\n"


def _octagon(cx: float, cy: float, w: float, h: float) -> list[tuple[float, float]]:
    c = min(w, h) * 0.3
    l, r, t, b = cx - w / 2, cx + w / 2, cy - h / 2, cy + h / 2
    return [(l + c, t), (r - c, t), (r, t + c), (r, b - c), (r - c, b), (l + c, b), (l, b - c), (l, t + c)]


def _svg_shape(shape: Shape) -> str:
    color, kind, dashed, _ = STYLE[shape.role]
    dash = ' stroke-dasharray="4,3"' if dashed else ""
    common = f'fill="{color}" stroke="black"{dash}'
    if kind == "ellipse":
        return (
            f'<ellipse cx="{shape.cx:.1f}" cy="{shape.cy:.1f}" rx="{shape.w / 2:.1f}" ry="{shape.h / 2:.1f}" {common}/>'
        )
    if kind == "octagon":
        points = " ".join(f"{x:.1f},{y:.1f}" for x, y in _octagon(shape.cx, shape.cy, shape.w, shape.h))
        return f'<polygon points="{points}" {common}/>'
    l, t, _, _ = shape.extent
    return f'<rect x="{l:.1f}" y="{t:.1f}" width="{shape.w:.1f}" height="{shape.h:.1f}" rx="4" {common}/>'


def _svg_edge(edge: Edge) -> str:
    dash = ' stroke-dasharray="5,4"' if edge.dashed else ""
    points = " ".join(f"{x:.1f},{y:.1f}" for x, y in edge.points)
    return f'<polyline points="{points}" fill="none" stroke="black"{dash} marker-end="url(#arrow)"/>'


def _svg_text(box: TextBox) -> str:
    return (
        f'<text x="{box.x:.1f}" y="{box.y:.1f}" font-size="{box.px:g}" fill="{box.color}">{xml_text(box.text)}</text>'
    )


def to_svg(sog: SOG) -> str:
    """A self-contained SVG (no Graphviz): shapes first, then edges, then every label on top."""
    picture = layout(sog)
    out = [
        f'<svg xmlns="http://www.w3.org/2000/svg" width="{picture.width:.0f}" height="{picture.height:.0f}" '
        f'viewBox="0 0 {picture.width:.0f} {picture.height:.0f}" font-family="Helvetica, Arial, sans-serif">',
        f"<title>{xml_text(picture.title)}</title>",
        '<defs><marker id="arrow" viewBox="0 0 10 10" refX="10" refY="5" markerWidth="8" '
        'markerHeight="8" orient="auto-start-reverse"><path d="M 0 0 L 10 5 L 0 10 z"/></marker></defs>',
        f'<rect width="{picture.width:.0f}" height="{picture.height:.0f}" fill="white"/>',
    ]
    out += [_svg_shape(s) for s in picture.shapes]
    out += [_svg_edge(e) for e in picture.edges]
    for kind, item, _ in picture.legend:
        if kind == "shape":
            out.append(_svg_shape(item))
        elif kind == "edge":
            out.append(_svg_edge(item))
    out += [_svg_text(t) for t in picture.texts()]
    out.append("</svg>")
    return "\n".join(out) + "\n"


def draw(sog: SOG):
    """The picture as a matplotlib figure (for PNG and PDF); needs matplotlib (the `sim` extra)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from matplotlib.patches import Ellipse, FancyArrowPatch, Polygon, Rectangle
    from matplotlib.path import Path as MplPath

    picture = layout(sog)
    dpi = 100.0
    fig = Figure(figsize=(picture.width / dpi, picture.height / dpi), dpi=dpi)
    FigureCanvasAgg(fig)  # a canvas of its own: no global backend switch
    ax = fig.add_axes((0, 0, 1, 1))
    ax.set_xlim(0, picture.width)
    ax.set_ylim(picture.height, 0)
    ax.axis("off")
    pt = 72.0 / dpi  # points per pixel

    def add_shape(shape: Shape, gid: str) -> None:
        color, kind, dashed, _ = STYLE[shape.role]
        style = {"facecolor": color, "edgecolor": "black", "linestyle": "--" if dashed else "-", "zorder": 1}
        l, t, _, _ = shape.extent
        if kind == "ellipse":
            patch = Ellipse((shape.cx, shape.cy), shape.w, shape.h, **style)
        elif kind == "octagon":
            patch = Polygon(_octagon(shape.cx, shape.cy, shape.w, shape.h), closed=True, **style)
        else:
            patch = Rectangle((l, t), shape.w, shape.h, **style)
        patch.set_gid(gid)
        ax.add_patch(patch)

    def add_edge(edge: Edge) -> None:
        if len(edge.points) < 2 or edge.points[0] == edge.points[-1]:
            return
        codes = [MplPath.MOVETO] + [MplPath.LINETO] * (len(edge.points) - 1)
        arrow = FancyArrowPatch(path=MplPath(edge.points, codes), arrowstyle="-|>", mutation_scale=12,
                                linestyle="--" if edge.dashed else "-", color="black", zorder=2)  # fmt: skip
        arrow.set_gid("edge")
        ax.add_patch(arrow)

    for shape in picture.shapes:
        add_shape(shape, f"shape:{shape.name}")
    for edge in picture.edges:
        add_edge(edge)
    for kind, item, _ in picture.legend:
        if kind == "shape":
            add_shape(item, "legend")
        elif kind == "edge":
            add_edge(item)
    owners = [*((f"label:{s.name}", t) for s in picture.shapes for t in s.labels),
              *(("edge", e.label) for e in picture.edges), *(("legend", t) for _, _, t in picture.legend)]  # fmt: skip
    for gid, box in owners:
        text = ax.text(box.x, box.y, box.text, fontsize=box.px * pt, color=box.color, family="DejaVu Sans",
                       va="baseline", ha="left", zorder=3)  # fmt: skip
        text.set_gid(gid)
    return fig


def image_bytes(sog: SOG, suffix: str) -> bytes:
    """The picture as PNG or PDF (``suffix`` ``.png`` or ``.pdf``); the same SOG gives the same bytes."""
    import io

    buffer = io.BytesIO()
    draw(sog).savefig(buffer, format=suffix.lstrip(".").lower(), metadata=_metadata(suffix))
    return buffer.getvalue()


def write_image(sog: SOG, path: Path) -> None:
    """Render PNG or PDF by the file's suffix."""
    Path(path).write_bytes(image_bytes(sog, Path(path).suffix))


def _metadata(suffix: str) -> dict:
    # no creation date, so the same SOG gives the same bytes
    return {"Software": None} if suffix.lower() == ".png" else {"CreationDate": None, "Producer": None}
