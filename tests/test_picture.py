"""The SOG picture: every label readable (no two texts overlap, none under a shape), on a
shipped chain with passive links and on a branching variant written here."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from vdc_compose.sog import build_sog
from vdc_compose.sog import picture as pic
from vdc_compose.variant import load_variant

REPO = Path(__file__).resolve().parents[1]
MODULES = REPO / "variants" / "modules"

BRANCHING = f"""
name: twin_boom
description: a column carrying two booms side by side, one ending in a passive pendulum
base: {{include: {MODULES}/base/fixed_z_up.yaml}}
links:
  - include: {MODULES}/links/hiab033_column.yaml
  - include: {MODULES}/links/hiab033_lift_boom.yaml
  - include: {MODULES}/links/hiab033_lift_boom.yaml
    name: port_side_boom
    joint: {{name: port_side_lift}}
  - include: {MODULES}/links/hiab033_tilt_boom.yaml
  - include: {MODULES}/links/hiab033_tilt_boom.yaml
    name: port_side_tip
    parent: port_side_boom
    joint: {{name: port_side_swing, passive: true}}
actuators:
  - include: {MODULES}/actuators/hiab033_slew_rack_and_pinion.yaml
  - include: {MODULES}/actuators/hiab033_lift_cylinder.yaml
  - include: {MODULES}/actuators/hiab033_lift_cylinder.yaml
    name: port_side_lift_cylinder
    joint: port_side_lift
  - include: {MODULES}/actuators/hiab033_tilt_cylinder.yaml
"""


@pytest.fixture(scope="module")
def branching(tmp_path_factory):
    path = tmp_path_factory.mktemp("branching") / "twin_boom.yaml"
    path.write_text(BRANCHING)
    return build_sog(load_variant(path))


def _sog(name: str):
    return build_sog(load_variant(REPO / "variants" / f"{name}.yaml"))


def _overlap(a, b) -> bool:
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def hidden_labels(fig) -> list[str]:
    """Problems of a drawn picture, measured on the rendered text (matplotlib's own extents)."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    ax = fig.axes[0]
    texts = [(t.get_gid(), t.get_text(), t.get_window_extent(renderer)) for t in ax.texts]
    shapes = {p.get_gid(): p for p in ax.patches if p.get_gid() and p.get_gid().startswith("shape:")}
    problems = []
    for i, (_, text_a, box_a) in enumerate(texts):
        for _, text_b, box_b in texts[i + 1 :]:
            if _overlap(box_a, box_b):
                problems.append(f"'{text_a}' overlaps '{text_b}'")
    for gid, text, box in texts:
        owner = gid.split(":", 1)[1] if gid.startswith("label:") else None
        for shape_gid, patch in shapes.items():
            name = shape_gid.split(":", 1)[1]
            if name == owner:
                corners = [(box.x0, box.y0), (box.x0, box.y1), (box.x1, box.y0), (box.x1, box.y1)]
                if not all(patch.contains_point(c) for c in corners):
                    problems.append(f"'{text}' sticks out of its shape {name}")
            elif _overlap(box, patch.get_window_extent(renderer)):
                problems.append(f"'{text}' lies under the shape {name}")
    return problems


@pytest.mark.parametrize("name", ["hiab033_grapple", "hiab033_wrist", "hsea_1dof"])
def test_shipped_pictures_hide_no_label(name):
    assert hidden_labels(pic.draw(_sog(name))) == []


def test_a_branching_tree_hides_no_label_and_keeps_branches_apart(branching):
    assert hidden_labels(pic.draw(branching)) == []
    layout = pic.layout(branching)
    shapes = {s.name: s for s in layout.shapes}
    # the two booms hang side by side under the column, each with its own subtree
    assert shapes["lift_boom"].cy == shapes["port_side_boom"].cy
    assert shapes["lift_cylinder"].extent[2] < shapes["port_side_boom"].extent[0]
    assert shapes["port_side_tip"].role == "passive_link" and shapes["tilt_boom"].role == "rigid_link"


def test_the_estimated_text_boxes_cover_the_rendered_text(branching):
    """The SVG has no renderer: its layout relies on estimates that must not be too small."""
    fig = pic.draw(branching)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    for text in fig.axes[0].texts:
        assert text.get_window_extent(renderer).width <= pic.text_width(text.get_text(), text.get_fontsize() / 0.72)


def test_the_check_finds_a_hidden_label(branching, monkeypatch):
    """A label moved under a shape and one onto another label must both be reported."""
    real = pic.layout

    def broken(sog):
        picture = real(sog)
        body = next(s for s in picture.shapes if s.name == "port_side_boom")
        edge = picture.edges[0]
        picture.edges[0] = pic.Edge(edge.points, edge.dashed, pic.TextBox(body.cx - 20, body.cy, "hidden"))
        picture.edges[1] = pic.Edge(picture.edges[1].points, False, pic.TextBox(body.cx - 20, body.cy + 2, "twin"))
        return picture

    monkeypatch.setattr(pic, "layout", broken)
    problems = hidden_labels(pic.draw(branching))
    assert "'hidden' lies under the shape port_side_boom" in problems
    assert "'hidden' overlaps 'twin'" in problems


def test_svg_and_dot_show_the_legend_and_passive_joints(branching):
    svg = pic.to_svg(branching)
    assert "Legend" in svg and "rigid link on a passive joint" in svg and 'stroke-dasharray="4,3"' in svg
    assert 'style="filled,dashed"' in pic.to_dot(branching)


@pytest.mark.parametrize("suffix, magic", [(".png", b"\x89PNG"), (".pdf", b"%PDF")])
def test_graph_writes_png_and_pdf_reproducibly(tmp_path, suffix, magic):
    out = tmp_path / f"arm{suffix}"
    written = []
    for _ in range(2):
        result = subprocess.run([sys.executable, "-m", "vdc_compose", "graph", str(REPO / "variants/hiab033_arm.yaml"),
                                 "-o", str(out)], capture_output=True, text=True, cwd=tmp_path)  # fmt: skip
        assert result.returncode == 0, result.stderr
        written.append(out.read_bytes())
    assert written[0].startswith(magic) and written[0] == written[1]
    assert [p.name for p in tmp_path.iterdir()] == [out.name]  # no partial file left


def test_graph_refuses_an_unknown_picture_format(tmp_path):
    result = subprocess.run([sys.executable, "-m", "vdc_compose", "graph", str(REPO / "variants/hiab033_arm.yaml"),
                             "-o", str(tmp_path / "arm.gif")], capture_output=True, text=True)  # fmt: skip
    assert result.returncode == 2 and ".png or .pdf" in result.stderr and not list(tmp_path.iterdir())
