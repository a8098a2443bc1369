"""The hostile corpus (tests/hostile/): every file ends as its header says (issue 11).

Each file composes, or is refused with exit 2 and a message naming file, line and field,
with no traceback and nothing written; tests/hostile/check.py is the same check for CI.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent / "hostile"))
import check  # noqa: E402

FILES = check.hostile_files()


def test_the_corpus_is_there():
    assert len(FILES) >= 10


@pytest.mark.parametrize("path", FILES, ids=[p.stem for p in FILES])
def test_hostile_file_ends_as_its_header_says(path):
    outcome = check.check_file(path)
    assert outcome.passed, "\n".join(outcome.problems)


def test_the_check_reports_a_wrong_expectation(tmp_path):
    """A header that does not match what compose does is reported, not passed."""
    body = (check.HERE / "link_name_c_keyword.yaml").read_text().split("\n", 2)[2]
    wrong = tmp_path / "wrong.yaml"
    text = "# expect-exit: 0\n# expect-message: wrote\n" + body.replace("../../variants", str(check.REPO / "variants"))
    wrong.write_text(text)
    outcome = check.check_file(wrong)
    assert not outcome.passed and any("exit 2, expected 0" in p for p in outcome.problems)
    missing = tmp_path / "no_header.yaml"
    missing.write_text("name: x\n")
    assert not check.check_file(missing).passed
