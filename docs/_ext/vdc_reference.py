"""Writes the reference pages from the code itself before Sphinx reads the sources.

``reference/cli.md`` from the typer app (every command, argument and option with its
help, type, choices and default) and ``reference/variant-format.md`` from the pydantic
schema of the variant (every model and field with its description). Generated at each
build, never committed, so a renamed option or field cannot leave the docs behind.
"""

from __future__ import annotations

from pathlib import Path


def _cell(text: object) -> str:
    return " ".join(str(text).split()).replace("|", "\\|")


def _param_type(param, context) -> str:
    """The type as the program's own help shows it (choices listed for enumerations)."""
    shown = getattr(param, "display_type", "")
    shown = shown(context) if callable(shown) else shown
    return _cell(shown).strip("<>") or "text"


def _default(param) -> str:
    if param.required:
        return "required"
    default = param.default
    if default is None or callable(default) or getattr(param, "is_flag", False) and default is False:
        return ""
    return f"`{default}`"


def cli_reference() -> str:
    """The CLI reference as Markdown, one section per command."""
    import typer

    from vdc_compose.cli import app

    group = typer.main.get_command(app)
    context = group.make_context("vdc-compose", [], resilient_parsing=True)
    lines = [
        "# Command-line reference",
        "",
        "Generated from the program itself when these pages are built. Also "
        "`python -m vdc_compose ...`. Exit codes: 0 success, 1 a verification or build "
        "failed, 2 bad input (the message names the file, line and field).",
        "",
        "| command | what it does |",
        "|---|---|",
    ]
    names = group.list_commands(context)
    for name in names:
        summary = (group.get_command(context, name).help or "").strip().splitlines()[0]
        lines.append(f"| [`{name}`](#vdc-compose-{name}) | {_cell(summary)} |")
    lines.append("")
    for name in names:
        command = group.get_command(context, name)
        sub = command.make_context(name, [], parent=context, resilient_parsing=True)
        paragraphs = [line.strip() for line in (command.help or "").strip().splitlines() if line.strip()]
        lines += [
            f"## vdc-compose {name}",
            "",
            *[x for par in paragraphs for x in (par, "")],
            "```text",
            " ".join(command.collect_usage_pieces(sub)).join([f"vdc-compose {name} ", ""]),
            "```",
            "",
        ]
        rows = []
        for param in command.params:
            if param.param_type_name == "argument":
                label = f"`{param.name.upper()}`"
            else:
                label = ", ".join(f"`{opt}`" for opt in [*param.opts, *param.secondary_opts])
            rows.append(
                f"| {label} | {_param_type(param, sub)} | {_default(param)} | "
                f"{_cell(getattr(param, 'help', '') or '')} |"
            )
        if rows:
            lines += ["| argument or option | type | default | meaning |", "|---|---|---|---|", *rows, ""]
    return "\n".join(lines) + "\n"


def _type_text(spec: dict) -> str:
    if "$ref" in spec:
        name = spec["$ref"].rsplit("/", 1)[-1]
        return f"[{name}](#{name.lower()})"
    if "anyOf" in spec:
        return " or ".join(_type_text(s) for s in spec["anyOf"])
    if "oneOf" in spec:
        return " or ".join(_type_text(s) for s in spec["oneOf"])
    if spec.get("type") == "array":
        return f"list of {_type_text(spec.get('items', {}))}"
    if "const" in spec:
        return f"`{spec['const']}`"
    if "enum" in spec:
        return " \\| ".join(f"`{v}`" for v in spec["enum"])
    return spec.get("type", "any")


def schema_reference(model_class=None, title: str = "Variant format reference", command: str = "schema") -> str:
    """A file format's reference as Markdown, one table per schema model."""
    if model_class is None:
        from vdc_compose.variant.format import Variant as model_class

    schema = model_class.model_json_schema()
    root = model_class.__name__
    models = {root: schema, **schema.get("$defs", {})}
    lines = [
        f"# {title}",
        "",
        "Generated from the pydantic schema when these pages are built. Units are SI; "
        f"`vdc-compose {command}` prints the same schema as JSON.",
        "",
    ]
    for name in sorted(models, key=lambda n: (n != root, n)):
        model = models[name]
        lines += [f"## {name}", "", _cell(model.get("description", "")), ""]
        props = model.get("properties", {})
        if not props:
            continue
        required = set(model.get("required", []))
        lines += ["| field | type | required / default | description |", "|---|---|---|---|"]
        for field, spec in props.items():
            default = "required" if field in required else (f"`{spec['default']}`" if "default" in spec else "")
            lines.append(
                f"| `{field}` | {_type_text(spec)} | {_cell(default)} | {_cell(spec.get('description', ''))} |"
            )
        lines.append("")
    return "\n".join(lines) + "\n"


def _write(app) -> None:
    target = Path(app.srcdir) / "reference"
    target.mkdir(exist_ok=True)
    from vdc_compose.scenario.schema import Scenario

    pages = {
        "cli.md": cli_reference(),
        "variant-format.md": schema_reference(),
        "scenario-format.md": schema_reference(Scenario, "Scenario format reference", "schema --scenario"),
    }
    for name, text in pages.items():
        path = target / name
        if not path.exists() or path.read_text() != text:
            path.write_text(text)


def setup(app):
    app.connect("builder-inited", _write)
    return {"parallel_read_safe": True, "version": "1"}
