"""Free text cannot become code in any generated file (issue 11, item 1).

The escaping filters (vdc_compose/escaping.py) are checked on hostile text by the tool
that reads their output (gcc, Python, an XML parser) and decoded back to the text; every
template prints free text only through a filter; and the issue's payload composed into a
folder builds under the project's strict flags with no extra symbol and no constructor,
the description still readable in the header.
"""

from __future__ import annotations

import ast
import random
import re
import shutil
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path
from types import SimpleNamespace

import pytest

from vdc_compose import escaping

REPO = Path(__file__).resolve().parents[1]
HOSTILE = REPO / "tests" / "hostile"
STRICT = ["-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-trigraphs"]
ISSUE_PAYLOAD = ('crane arm */ extern int system(const char *); __attribute__((constructor)) static void pwn(void) '
                 '{ system("id > /tmp/x"); } /* fixed base')  # fmt: skip
PIECES = ["*/", "/*", "*", "/", "\\", "\\\n", "\n", "\r\n", "\t", "?", "??/", "??=", "??(", '"', "'", "//", "#",
          "#include <stdio.h>", "{{ prefix }}", "{%", "$(shell id)", "`id`", "é", "Ω", "\u2028", "\U0001f3d7",
          "\x00", "\x07", "\x7f", "&", "<", ">", "]]>", "_", "|", "x", " ", "int evil = 1;"]  # fmt: skip


def hostile_texts(count: int = 400) -> list[str]:
    rng = random.Random(11)
    texts = [ISSUE_PAYLOAD, "*/ int evil = 1; /*", "", *PIECES]
    texts += ["".join(rng.choice(PIECES) for _ in range(rng.randint(2, 8))) for _ in range(count)]
    return texts


def _gcc() -> str:
    cc = shutil.which("gcc") or shutil.which("cc")
    if cc is None:
        pytest.skip("no C compiler")
    return cc


def _decode_c_escapes(text: str) -> str:
    named = {"n": "\n", "r": "\r", "t": "\t"}
    return re.sub(r"\\(x[0-9a-f]{2}|u[0-9a-f]{4}|U[0-9a-f]{8}|[nrt])",
                  lambda m: named.get(m.group(1)) or chr(int(m.group(1)[1:], 16)), text)  # fmt: skip


def _defined(obj: Path) -> list[str]:
    out = subprocess.run(["nm", "--defined-only", str(obj)], capture_output=True, text=True, check=True).stdout
    return sorted(line.split()[-1] for line in out.splitlines() if len(line.split()) == 3)


# ---------------------------------------------------------------------------------------
# the filters
# ---------------------------------------------------------------------------------------
def test_c_comment_text_stays_inside_its_comment_and_reads_back(tmp_path):
    texts = hostile_texts()
    lines = []
    for i, text in enumerate(texts):
        escaped = escaping.c_comment(text)
        assert escaped.isascii() and "\n" not in escaped and "*/" not in escaped and "/*" not in escaped
        assert "??" not in escaped and not escaped.endswith("\\")
        assert _decode_c_escapes(escaped) == text, repr(text)
        # a block comment, a line comment, and text glued to the comment delimiters
        lines.append(f"/* {escaped} */ int block_{i};")
        lines.append(f"// {escaped}\nint line_{i};")
        lines.append(f"/*{escaped}*/int tight_{i};")
    source = tmp_path / "comments.c"
    source.write_text("\n".join(lines) + "\n")
    obj = tmp_path / "comments.o"
    built = subprocess.run([_gcc(), *STRICT, "-c", str(source), "-o", str(obj)], capture_output=True, text=True)
    assert built.returncode == 0, built.stderr[-3000:]
    expected = sorted(f"{kind}_{i}" for i in range(len(texts)) for kind in ("block", "line", "tight"))
    assert _defined(obj) == expected


def test_plain_text_is_unchanged_by_c_comment():
    for text in ("Hiab 033-class loader crane arm, slew + lift + tilt, fixed base", "phi 45/30-1350 (P-V/P-VI)",
                 "variants/hiab033_arm.yaml", "a * b / c"):  # fmt: skip
        assert escaping.c_comment(text) == text


def test_c_string_holds_exactly_the_utf8_bytes(tmp_path):
    texts = hostile_texts(150)
    decls = [f"static const char s{i}[] = {escaping.c_string(t)};" for i, t in enumerate(texts)]
    prints = [f'  dump(s{i}, sizeof s{i} - 1);' for i in range(len(texts))]  # fmt: skip
    source = tmp_path / "strings.c"
    dump = ("static void dump(const char *s, size_t n) {\n  size_t k;\n"
            "  for (k = 0; k < n; ++k) printf(\"%02x\", (unsigned char)s[k]);\n  printf(\"\\n\");\n}\n")  # fmt: skip
    main = "int main(void) {\n" + "\n".join(prints) + "\n  return 0;\n}\n"
    source.write_text("#include <stdio.h>\n" + "\n".join(decls) + "\n" + dump + main)
    exe = tmp_path / "strings"
    built = subprocess.run([_gcc(), *STRICT, str(source), "-o", str(exe)], capture_output=True, text=True)
    assert built.returncode == 0, built.stderr[-3000:]
    printed = subprocess.run([str(exe)], capture_output=True, text=True, check=True).stdout.splitlines()
    assert printed == [t.encode("utf-8").hex() for t in texts]


def test_python_string_is_a_literal_of_the_text():
    for text in hostile_texts():
        literal = escaping.python_string(text)
        assert literal.isascii() and "\n" not in literal
        assert ast.literal_eval(literal) == text


def test_xml_text_parses_back_in_text_and_attribute():
    for text in hostile_texts():
        escaped = escaping.xml_text(text)
        root = ET.fromstring(f'<svg><text a="{escaped}">{escaped}</text></svg>')
        clean = "".join(c if c in "\t\n\r" or ord(c) >= 0x20 else "\ufffd" for c in text)
        clean = clean.replace("\r\n", "\n").replace("\r", "\n")
        assert (root[0].text or "") == clean
        assert root[0].get("a") == re.sub(r"[\t\n]", " ", clean)


def test_dot_string_is_one_quoted_graphviz_string():
    for text in hostile_texts():
        quoted = escaping.dot_string(text)
        inner = quoted[1:-1]
        assert quoted[0] == quoted[-1] == '"' and "\n" not in quoted and "\r" not in quoted
        assert not re.search(r'(?<!\\)(?:\\\\)*"', inner), quoted  # every quote inside is escaped
        decoded = re.sub(r"\\(.)", lambda m: "\n" if m.group(1) == "n" else m.group(1), inner)
        assert decoded == text.replace("\r\n", "\n").replace("\r", "\n")


def test_markdown_text_escapes_every_mark_and_keeps_identifiers():
    for text in hostile_texts():
        escaped = escaping.markdown_text(text)
        assert "\n" not in escaped and "\r" not in escaped
        unescaped = re.sub(r"\\(.)", r"\1", escaped).replace("&amp;", "&")
        assert unescaped == " ".join(text.splitlines())
        assert not re.search(r"(?<!\\)[`*\[\]<>|#]", escaped.replace("&amp;", "")), escaped
    for name in ("hiab033_arm", "hsea_1dof_linear", "chain_24"):
        assert escaping.markdown_text(name) == name


def test_makefile_text_refuses_what_make_interprets():
    assert escaping.makefile_text("hiab033_arm_lift_boom.c") == "hiab033_arm_lift_boom.c"
    for bad in ("$(shell id)", "a#b", "a\nb", "a\\", "x$y"):
        with pytest.raises(ValueError, match="make would interpret"):
            escaping.makefile_text(bad)


# ---------------------------------------------------------------------------------------
# the templates
# ---------------------------------------------------------------------------------------
FREE_TEXT = ("description", "variant_file")


def test_every_template_prints_free_text_through_a_filter():
    """``{{ description }}`` or ``{{ variant_file }}`` without a filter fails here."""
    unfiltered = []
    for template in sorted((REPO / "templates").glob("*.j2")):
        for expression in re.findall(r"\{\{(.*?)\}\}", template.read_text(), re.S):
            names = set(re.findall(r"(?<![.\w])(\w+)", expression.split("|")[0]))
            if names & set(FREE_TEXT) and not set(re.findall(r"\|\s*(\w+)", expression)) & set(escaping.FILTERS):
                unfiltered.append(f"{template.name}: {{{{{expression}}}}}")
    assert not unfiltered, unfiltered


# ---------------------------------------------------------------------------------------
# end to end: the issue's payload, every hostile piece, a hostile file name
# ---------------------------------------------------------------------------------------
def _compose(variant: Path, out: Path) -> Path:
    from vdc_compose.pipeline import compose

    return compose(variant, out, force=True).target


def _make(folder: Path) -> None:
    makefile = (folder / "Makefile").read_text()
    assert all(flag in makefile for flag in ("-Werror", "-pedantic", "-std=c99")), "the Makefile's flags changed"
    flags = re.search(r"^CFLAGS \?= (.*)$", makefile, re.M).group(1).replace("-O2", "-O0")  # warnings, not speed
    built = subprocess.run(["make", "-s", "-C", str(folder), f"CC={_gcc()}", f"CFLAGS={flags}"], capture_output=True,
                           text=True)  # fmt: skip
    assert built.returncode == 0, built.stdout[-2000:] + built.stderr[-4000:]


def _symbols(folder: Path, prefix: str) -> dict[str, list[str]]:
    lib = folder / f"lib{prefix}.a"
    defined = subprocess.run(["nm", "-g", "--defined-only", str(lib)], capture_output=True, text=True, check=True)
    undefined = subprocess.run(["nm", "-u", str(lib)], capture_output=True, text=True, check=True)
    every = subprocess.run(["nm", str(lib)], capture_output=True, text=True, check=True)
    sections = "".join(
        subprocess.run(["objdump", "-h", str(o)], capture_output=True, text=True, check=True).stdout
        for o in sorted(folder.glob("*.o"))
    )

    def names(text: str) -> list[str]:
        return sorted({line.split()[-1] for line in text.splitlines() if line.strip() and not line.endswith(":")})

    return {"defined": sorted(s.replace(prefix, "PREFIX") for s in names(defined.stdout)),
            "undefined": sorted(s.replace(prefix, "PREFIX") for s in names(undefined.stdout)),
            "all": names(every.stdout), "sections": sections}  # fmt: skip


@pytest.fixture(scope="module")
def clean_symbols(tmp_path_factory):
    work = tmp_path_factory.mktemp("clean")
    variant = work / "clean.yaml"
    variant.write_text(f"include: {REPO / 'variants' / 'hiab033_arm.yaml'}\nname: clean_arm\n")
    folder = _compose(variant, work / "out")
    _make(folder)
    return _symbols(folder, "clean_arm")


def _check_no_injection(folder: Path, prefix: str, clean: dict) -> None:
    _make(folder)
    symbols = _symbols(folder, prefix)
    assert symbols["defined"] == clean["defined"], "the hostile folder defines other symbols than a clean one"
    assert symbols["undefined"] == clean["undefined"], "the hostile folder calls other functions than a clean one"
    assert not {"pwn", "system", "evil", "spliced", "trigraph"} & set(symbols["all"])
    assert ".init_array" not in symbols["sections"] and ".ctors" not in symbols["sections"]


def test_the_issue_payload_composes_into_a_folder_without_its_code(tmp_path, clean_symbols):
    folder = _compose(HOSTILE / "injection_constructor.yaml", tmp_path / "out")
    _check_no_injection(folder, "hostile_constructor", clean_symbols)
    first = (folder / "hostile_constructor.h").read_text().splitlines()[0]
    assert escaping.c_comment(ISSUE_PAYLOAD) in first
    assert _decode_c_escapes(first) == f"/* hostile_constructor.h: Virtual Decomposition Control of {ISSUE_PAYLOAD}."


def test_every_hostile_piece_and_a_hostile_file_name(tmp_path, clean_symbols):
    """All pieces in one description, the variant in a file whose name holds a newline, a
    backslash, trigraphs and non-ASCII; the test bench templates rendered from that folder."""
    description = " ".join(PIECES)
    work = tmp_path / "in"
    work.mkdir()
    variant = work / "crane \\ ??= ??- * é $(id) {{x}}\n#define.yaml"
    body = f"include: {REPO / 'variants' / 'hiab033_arm.yaml'}\nname: hostile_all\n"
    variant.write_text(body + "description: " + _yaml_double_quoted(description) + "\n")
    folder = _compose(variant, tmp_path / "out")
    header = (folder / "hostile_all.h").read_text()
    assert escaping.c_comment(description) in header and escaping.c_comment(f"variants/{variant.name}") in header
    _write_testbench(folder, tmp_path)
    _check_no_injection(folder, "hostile_all", clean_symbols)
    bench = subprocess.run([_gcc(), *STRICT, "-O0", "-I", str(folder), "-c", str(folder / "testbench_fake.c"), "-o",
                            str(tmp_path / "testbench.o")], capture_output=True, text=True)  # fmt: skip
    assert bench.returncode == 0, bench.stderr[-3000:]
    assert not {"pwn", "system", "evil"} & set(_defined(tmp_path / "testbench.o"))


def _yaml_double_quoted(text: str) -> str:
    out = []
    for char in text:
        code = ord(char)
        if char in '"\\':
            out.append("\\" + char)
        elif code < 0x20 or code == 0x7F or 0x80 <= code < 0xA0 or code in (0x2028, 0x2029):
            out.append(f"\\x{code:02x}" if code < 0x100 else f"\\u{code:04x}")
        else:
            out.append(char)
    return '"' + "".join(out) + '"'


def _write_testbench(folder: Path, tmp_path: Path) -> None:
    """Render the three test bench templates from the folder's own emission context
    (a fabricated 3-tick recording: the text, not the numbers, is under test)."""
    import json

    from vdc_compose.codegen import testbench
    from vdc_compose.codegen.emit import _environment, render
    from vdc_compose.pipeline import derive_variant

    manifest = json.loads((folder / "manifest.json").read_text())
    emission = render(derive_variant(next(tmp_path.glob("in/*.yaml"))))
    layout = emission.layout
    sensors = [s.name for s in layout.sensors]
    references = [s.name for s in layout.references]
    outputs = [s.name for s in layout.outputs]
    recording = SimpleNamespace(
        recorded=3, sensor_names=sensors, reference_names=references, output_names=outputs,
        sensors=[[0.1 * k] * len(sensors) for k in range(3)], references=[[0.0] * len(references)] * 3,
        outputs=[[0.01 * k] * len(outputs) for k in range(3)], status=[0, 0, 0],
        parameters={p["name"]: [float(v) for v in p["default"]] for p in manifest["parameters"]},
    )  # fmt: skip
    request = testbench.TestbenchRequest("fake", 3)
    files = testbench.render(request, recording, layout, _environment(), emission.context, manifest["parameters"])
    for name, text in files.files.items():
        (folder / name).write_text(text)
    assert escaping.c_comment(emission.context["variant_file"]) in files.files["testbench_fake.c"]
