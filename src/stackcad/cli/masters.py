"""``stackcad masters``: list the master shapes with their parameters; ``show`` draws one.

Registered on the main command by ``cli/__init__.py``. Only click is imported here; the masters,
build123d and matplotlib load inside the commands, so ``stackcad --help`` stays fast.
Errors are StackErrors, which the main command turns into a one-line message and exit 2.
"""

from __future__ import annotations

import ast
from pathlib import Path

import click


@click.group(invoke_without_command=True)
@click.pass_context
def masters(ctx):
    """List the master shapes (stackcad.masters) with their parameters and defaults.

    \b
    stackcad masters                          every master, its parameters and defaults
    stackcad masters show spur_gear -o g.svg  draw a master's example stack (.svg or .png)
    stackcad masters show spur_gear -o g.png -p teeth=30 -p module=2
    """
    if ctx.invoked_subcommand is None:
        _list()


@masters.command("list")
def list_():
    """List every master with its parameters, defaults and units."""
    _list()


def _list() -> None:
    from rich.console import Console
    from rich.table import Table

    from ..masters import catalogue

    console = Console(soft_wrap=False)
    for m in catalogue():
        table = Table(title=f"[bold]{m.name}[/bold] ({m.family}): {m.summary}", title_justify="left",
                      show_lines=False, expand=False)
        table.add_column("parameter", style="bold", no_wrap=True)
        table.add_column("default", no_wrap=True)
        table.add_column("meaning (mm, degrees)")
        for p in m.parameters():
            table.add_row(p.name, p.default_text, p.doc.replace("``", ""))
        console.print(table)


@masters.command()
@click.argument("name")
@click.option("-o", "--output", required=True, type=click.Path(dir_okay=False, path_type=Path),
              help="Picture to write: .svg or .png.")
@click.option("-p", "--param", "params", multiple=True, metavar="NAME=VALUE",
              help="Override a parameter of the master (a Python literal), e.g. -p teeth=30. Repeatable.")
def show(name, output, params):
    """Draw NAME's example stack: a top view of each sheet, its parts coloured by body."""
    from ..masters.catalogue import master
    from ..masters.render import derived, render

    entry = master(name)
    values = _parse(params, {p.name for p in entry.parameters(hidden={"stack"})})
    stack, placed = entry.example(**values)
    notes = derived(placed)
    render(stack, output, title=f"{entry.name}: {entry.summary}", notes=notes)
    click.echo(f"wrote {output}")
    for line in notes:
        click.echo(f"  {line}")


def _parse(params, known: set[str]) -> dict:
    from ..errors import StackError

    values = {}
    for item in params:
        key, sep, text = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise StackError(f"-p {item!r}: give NAME=VALUE, e.g. -p teeth=30")
        if key not in known:
            raise StackError(f"-p {key}: not a parameter of this master (its parameters: {', '.join(sorted(known))})")
        try:
            values[key] = ast.literal_eval(text)
        except (ValueError, SyntaxError):
            values[key] = text  # a bare word: a string such as cover=square
    return values
