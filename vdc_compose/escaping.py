"""Escaping of free text (a variant's description, its file name) per target file type.

Each function takes any string and returns text that, placed where its name says, is
read back as that same text and nothing else: it cannot end a comment or a string, start
a preprocessor line or a make recipe, or expand a variable. They are the Jinja2 filters
of the same name (codegen/emit.py; every template prints free text only through the
filter of its target) and quote the names in the SOG picture (sog/picture.py). A leaf
module: any stage may use it. Tested with hostile text in tests/test_escaping.py.
"""

from __future__ import annotations

import re
from html import escape as _html_escape

__all__ = ["FILTERS", "c_comment", "c_string", "dot_string", "makefile_text", "markdown_text", "python_string",
           "xml_text"]  # fmt: skip

_C_NAMED = {"\n": "\\n", "\r": "\\r", "\t": "\\t"}


def _c_escape(char: str) -> str:
    code = ord(char)
    if char in _C_NAMED:
        return _C_NAMED[char]
    if code < 0x80:
        return f"\\x{code:02x}"
    return f"\\u{code:04x}" if code <= 0xFFFF else f"\\U{code:08x}"


def c_comment(text: str) -> str:
    """Text for the inside of a ``/* ... */`` comment, on one line, ASCII only.

    A character that could end or open a comment (``*/``, ``/*``), splice a line (``\\``,
    also as the trigraph ``??/``), start a new line, or is not printable ASCII is written
    as a C escape (``\\x2f``, ``\\n``, ``\\u00e9``): inside a comment that is inert text,
    and a reader sees what was meant. Plain text is returned unchanged.
    """
    out: list[str] = []
    last = ""
    for i, char in enumerate(text):
        following = text[i + 1] if i + 1 < len(text) else ""
        code = ord(char)
        if char == "\\" or not 0x20 <= code < 0x7F:
            piece = _c_escape(char)
        elif char == "/" and (last in ("*", "") or following in ("*", "")):
            piece = _c_escape(char)  # "*/" or "/*", also across the edges of the inserted text
        elif char == "*" and (last in ("/", "") or following in ("/", "")):
            piece = _c_escape(char)
        elif char == "?" and (last in ("?", "") or following in ("?", "")):
            piece = _c_escape(char)  # no "??" is left for a trigraph
        else:
            piece = char
        out.append(piece)
        last = piece[-1]
    return "".join(out)


def c_string(text: str) -> str:
    """A complete C string literal (quotes included) holding ``text`` as UTF-8 bytes.

    Everything outside printable ASCII, quotes, backslashes and ``?`` (trigraphs) is an
    octal escape, which, unlike ``\\x``, never swallows a following hex digit.
    """
    out = []
    for byte in text.encode("utf-8"):
        char = chr(byte)
        if char in '"\\?' or not 0x20 <= byte < 0x7F:
            out.append(f"\\{byte:03o}")
        else:
            out.append(char)
    return '"' + "".join(out) + '"'


def python_string(text: str) -> str:
    """A Python string literal of ``text`` (ASCII, usable in code and docstrings alike)."""
    return ascii(str(text))


_MAKE_UNSAFE = re.compile(r"[$#\\\n\r\x00]")


def makefile_text(text: str) -> str:
    """Text for a Makefile line (a comment or a value); refuses what make would interpret.

    ``$`` expands (``$(shell ...)``), ``#`` starts a comment, a newline a new rule and a
    trailing backslash continues the line; none has an escape that works everywhere in
    make, so such text is refused (ValueError), never written.
    """
    bad = _MAKE_UNSAFE.search(text)
    if bad:
        raise ValueError(f"text {text!r} holds {bad.group()!r}, which make would interpret; refused for a Makefile")
    return text


# Punctuation with a Markdown meaning; "_" only where it could open or close emphasis
# (an underscore between two letters or digits cannot, CommonMark 6.2), so identifiers
# such as hiab033_arm read unchanged.
_MARKDOWN_SPECIAL = re.compile(r"[\\`*{}\[\]()<>#+\-.!|~]|(?<![A-Za-z0-9])_|_(?![A-Za-z0-9])")


def markdown_text(text: str) -> str:
    """Inline Markdown text: every mark with a Markdown meaning backslash-escaped, ``&`` as
    an entity, line breaks as spaces (a table cell or a heading stays one line)."""
    flat = " ".join(str(text).splitlines())
    return _MARKDOWN_SPECIAL.sub(lambda m: "\\" + m.group(), flat.replace("&", "&amp;"))


def xml_text(text: str) -> str:
    """Text or attribute value for XML/SVG: ``& < > " '`` as entities, control
    characters (not allowed in XML 1.0) as U+FFFD."""
    cleaned = "".join(c if c in "\t\n\r" or ord(c) >= 0x20 else "\ufffd" for c in str(text))
    return _html_escape(cleaned, quote=True)


def dot_string(text: str) -> str:
    """A complete Graphviz double-quoted string (quotes included): ``"`` and ``\\``
    escaped, line breaks as ``\\n``."""
    body = str(text).replace("\\", "\\\\").replace('"', '\\"')
    body = body.replace("\r\n", "\\n").replace("\n", "\\n").replace("\r", "\\n")
    return '"' + body + '"'


FILTERS = {
    "c_comment": c_comment,
    "c_string": c_string,
    "python_string": python_string,
    "makefile_text": makefile_text,
    "markdown_text": markdown_text,
    "xml_text": xml_text,
    "dot_string": dot_string,
}
