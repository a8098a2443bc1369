"""One located-YAML read (variant/loader.read_located) behind the variant, scenario and sweep loaders."""

from __future__ import annotations

import pytest

from vdc_compose.scenario.loader import ScenarioError, load_scenario
from vdc_compose.variant.loader import VariantError, load_variant, read_located


def test_read_located_follows_includes_and_locates_values(tmp_path):
    (tmp_path / "part.yaml").write_text("b: 2\nc: 3\n")
    (tmp_path / "top.yaml").write_text("a: 1\nnested:\n  include: part.yaml\n  c: 4\n")
    data, source = read_located(tmp_path / "top.yaml", "test")
    assert data == {"a": 1, "nested": {"b": 2, "c": 4}}
    assert source.locate(("nested", "b")).line == 1 and source.locate(("nested", "c")).line == 4


@pytest.mark.parametrize("load, error, what", [(load_variant, VariantError, "variant"),
                                               (load_scenario, ScenarioError, "scenario")])  # fmt: skip
def test_a_list_at_top_level_is_refused_by_each_loader_in_its_own_words(tmp_path, load, error, what):
    path = tmp_path / "f.yaml"
    path.write_text("- 1\n- 2\n")
    with pytest.raises(error, match=f"a {what} file must hold a mapping at top level") as caught:
        load(path)
    assert type(caught.value) is error and caught.value.location.line == 1


def test_a_syntax_error_in_an_include_is_the_callers_error_with_its_file_and_line(tmp_path):
    (tmp_path / "bad.yaml").write_text("a: 1\nb: [unclosed\n")
    (tmp_path / "top.yaml").write_text("include: bad.yaml\n")
    with pytest.raises(ScenarioError) as caught:
        read_located(tmp_path / "top.yaml", "scenario", ScenarioError)
    assert caught.value.location.file.name == "bad.yaml" and caught.value.location.line >= 2


def test_the_sweep_loader_uses_it(tmp_path):
    pytest.importorskip("pyarrow")
    from vdc_compose.sweep import SweepError, load_sweep

    path = tmp_path / "s.yaml"
    path.write_text("just text\n")
    with pytest.raises(SweepError, match="a sweep file must hold a mapping at top level"):
        load_sweep(path)
