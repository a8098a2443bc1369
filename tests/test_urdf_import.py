"""``vdc-compose from-urdf``: a URDF read with yourdfpy becomes a variant skeleton.

Round trip: every shipped variant's ``urdf`` export, imported and exported again, gives
Pinocchio the same joints, placements and inertial parameters (to 1e-12). URDFs not made
by this tool (one written by hand here, and the UR5 and Panda of example-robot-data when
that package is installed) must give the same RNEA through the skeleton as Pinocchio
computes on the original file.
"""

from __future__ import annotations

import importlib.metadata
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import REPO, VARIANTS

pin = pytest.importorskip("pinocchio")
pytest.importorskip("yourdfpy", reason="yourdfpy is in the urdf and test extras")

from vdc_compose.urdf import to_urdf  # noqa: E402
from vdc_compose.urdf_import import read_urdf, skeleton_yaml  # noqa: E402
from vdc_compose.variant import load_variant  # noqa: E402

HAND_WRITTEN = REPO / "tests" / "urdf" / "hand_written_arm.urdf"
ALL_SHIPPED = sorted(VARIANTS.glob("*.yaml")) + sorted(VARIANTS.glob("*/*.yaml"))


def import_and_export(urdf_path: Path, tmp_path: Path) -> str:
    """URDF -> skeleton YAML (written and loaded as a variant) -> URDF text."""
    skeleton = tmp_path / f"{urdf_path.stem}_skeleton.yaml"
    skeleton.write_text(skeleton_yaml(read_urdf(urdf_path)))
    return to_urdf(load_variant(skeleton))


def model(urdf_text: str):
    return pin.buildModelFromXML(urdf_text)


def by_joint_name(m) -> dict[str, int]:
    return {name: i for i, name in enumerate(m.names) if i > 0}


def assert_rnea_matches(original, imported, seed: int = 3, samples: int = 5) -> None:
    """Joint torques of the two models on random states, joints matched by name."""
    rng = np.random.default_rng(seed)
    ids_o, ids_i = by_joint_name(original), by_joint_name(imported)
    assert set(ids_o) == set(ids_i)
    data_o, data_i = original.createData(), imported.createData()
    for _ in range(samples):
        state = {name: rng.uniform(-1, 1, 3) for name in ids_o}
        vectors = []
        for m, ids in ((original, ids_o), (imported, ids_i)):
            q, v, a = np.zeros(m.nq), np.zeros(m.nv), np.zeros(m.nv)
            for name, j in ids.items():
                q[m.joints[j].idx_q], v[m.joints[j].idx_v], a[m.joints[j].idx_v] = state[name]
            vectors.append((q, v, a))
        tau_o = pin.rnea(original, data_o, *vectors[0])
        tau_i = pin.rnea(imported, data_i, *vectors[1])
        for name in ids_o:
            t_o = tau_o[original.joints[ids_o[name]].idx_v]
            t_i = tau_i[imported.joints[ids_i[name]].idx_v]
            assert t_i == pytest.approx(t_o, rel=1e-9, abs=1e-9 * max(1.0, np.abs(tau_o).max())), name


@pytest.mark.parametrize("variant", ALL_SHIPPED, ids=lambda p: p.stem)
def test_round_trip_of_the_shipped_exports(variant, tmp_path):
    exported = tmp_path / f"{variant.stem}.urdf"
    exported.write_text(to_urdf(load_variant(variant)))
    original, again = model(exported.read_text()), model(import_and_export(exported, tmp_path))
    assert list(original.names) == list(again.names)
    for j in range(1, original.njoints):
        assert np.abs(original.jointPlacements[j].homogeneous - again.jointPlacements[j].homogeneous).max() < 1e-12
        a, b = original.inertias[j], again.inertias[j]
        scale = max(1.0, a.mass)
        assert abs(a.mass - b.mass) <= 1e-12 * scale
        assert np.abs(a.lever - b.lever).max() <= 1e-12
        assert np.abs(a.inertia - b.inertia).max() <= 1e-12 * max(1.0, np.abs(a.inertia).max())
    assert_rnea_matches(original, again)


def test_round_trip_keeps_the_variant_fields_exactly(tmp_path):
    """Without a tool to lump, links, joints and limits come back as written in the YAML."""
    variant = load_variant(VARIANTS / "hiab033_arm.yaml")
    exported = tmp_path / "arm.urdf"
    exported.write_text(to_urdf(variant))
    skeleton = tmp_path / "arm.yaml"
    skeleton.write_text(skeleton_yaml(read_urdf(exported)))
    again = load_variant(skeleton)
    for mine, theirs in zip(again.links, variant.links, strict=True):
        assert (mine.name, mine.parent, mine.joint.name, mine.joint.type) == (
            theirs.name, theirs.parent, theirs.joint.name, theirs.joint.type)  # fmt: skip
        assert np.allclose(mine.joint.origin.xyz, theirs.joint.origin.xyz, rtol=0, atol=1e-12)
        assert np.allclose(mine.joint.origin.rpy, theirs.joint.origin.rpy, rtol=0, atol=1e-12)
        assert mine.joint.limits == theirs.joint.limits
        assert mine.inertial.mass == pytest.approx(theirs.inertial.mass, rel=1e-12)
        assert np.allclose(mine.inertial.com, theirs.inertial.com, rtol=0, atol=1e-12)
        assert np.allclose(mine.inertial.inertia, theirs.inertial.inertia, rtol=1e-12, atol=1e-12)


def test_hand_written_urdf_rnea_matches_pinocchio(tmp_path):
    """Fixed joints lumped, rotated inertial frames turned, axes normalised: same torques."""
    original = pin.buildModelFromUrdf(str(HAND_WRITTEN))
    imported = model(import_and_export(HAND_WRITTEN, tmp_path))
    assert imported.nq == 4 and original.nv == 4
    assert_rnea_matches(original, imported, samples=10)


def test_skeleton_lists_the_actuators_to_add_and_compose_asks_for_them(tmp_path):
    out = tmp_path / "arm.yaml"
    result = subprocess.run([sys.executable, "-m", "vdc_compose", "from-urdf", str(HAND_WRITTEN), "-o", str(out)],
                            cwd=REPO, capture_output=True, text=True)  # fmt: skip
    assert result.returncode == 0, result.stderr
    text = out.read_text()
    for joint in ("turn (continuous", "shoulder (revolute", "elbow (revolute", "extend (prismatic"):
        assert f"#     {joint}" in text
    assert "lumped here: elbow_housing" in text and "lumped here: gripper" in text
    assert "pedestal" in text.split("# Welded to the fixed base")[1].splitlines()[0]
    composed = subprocess.run([sys.executable, "-m", "vdc_compose", "compose", str(out), "-o", str(tmp_path / "g")],
                              cwd=REPO, capture_output=True, text=True)  # fmt: skip
    assert composed.returncode == 2 and "has no actuator" in composed.stderr


@pytest.mark.parametrize(
    ("snippet", "line", "reason"),
    [
        ('<joint name="shoulder" type="revolute">', None, None),
        ('<joint name="shoulder" type="floating">', 40, "joint shoulder: a floating joint has no variant equivalent"),
        ('<limit lower="-1.2" upper="1.6" effort="250" velocity="1.5"/>', 40, None),
    ],
    ids=["valid", "floating", "no-limits"],
)
def test_urdfs_the_format_cannot_hold_exit_2_naming_the_line(tmp_path, snippet, line, reason):
    text = HAND_WRITTEN.read_text()
    if reason is None and line is not None:  # drop the shoulder's limits
        text = text.replace(snippet, "")
        reason = "joint shoulder: needs <limit lower=... upper=...>"
    else:
        text = text.replace('<joint name="shoulder" type="revolute">', snippet)
    bad = tmp_path / "bad.urdf"
    bad.write_text(text)
    command = [sys.executable, "-m", "vdc_compose", "from-urdf", str(bad), "-o", str(tmp_path / "v.yaml")]
    result = subprocess.run(command, cwd=REPO, capture_output=True, text=True)
    if line is None:
        assert result.returncode == 0, result.stderr
        return
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert f"bad.urdf:{line}: {reason}" in result.stderr
    assert not (tmp_path / "v.yaml").exists()


def robots_folder() -> Path | None:
    """example-robot-data's robots/ folder (pip package), if installed."""
    if os.environ.get("EXAMPLE_ROBOT_DATA_ROBOTS"):
        return Path(os.environ["EXAMPLE_ROBOT_DATA_ROBOTS"])
    try:
        dist = importlib.metadata.distribution("example-robot-data")
    except importlib.metadata.PackageNotFoundError:
        return None
    return Path(dist.locate_file("cmeel.prefix/share/example-robot-data/robots"))


@pytest.mark.skipif(robots_folder() is None, reason="example-robot-data is not installed (131 MB; not in the extras)")
@pytest.mark.parametrize("robot", ["ur_description/urdf/ur5_robot.urdf", "panda_description/urdf/panda.urdf"])
def test_example_robot_data_rnea_matches_pinocchio(robot, tmp_path):
    path = robots_folder() / robot
    original = pin.buildModelFromUrdf(str(path))
    assert_rnea_matches(original, model(import_and_export(path, tmp_path)), samples=10)
