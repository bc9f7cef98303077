"""``hwpg commands``: the command language, listed from the registry itself."""

from __future__ import annotations

import click


@click.command()
@click.option("--markdown", is_flag=True, help="Print the Markdown table of docs/commands.md.")
@click.argument("name", required=False)
def commands(markdown: bool, name: str | None) -> None:
    """List every :command of the script language: arguments, units, default, strategy.

    With NAME, show one command.
    """
    from hwpg_cli.errors import BadInput
    from hwpg_cli.language.registry import REGISTRY, UnknownCommand
    from hwpg_cli.plugins import load_plugins

    load_plugins()
    if markdown:
        click.echo(REGISTRY.markdown(), nl=False)
        return
    specs = REGISTRY.specs()
    if name:
        try:
            specs = [REGISTRY.get(name.lstrip(":"))]
        except UnknownCommand:
            near = REGISTRY.suggest(name.lstrip(":"))
            hint = f"; did you mean {', '.join(':' + n for n in near)}?" if near else ""
            raise BadInput(f"unknown command {name!r}{hint}") from None
    for s in specs:
        click.echo(s.signature())
        click.echo(f"    {s.help_text()}")
        for a in s.args:
            click.echo(f"    {a.describe():<16} {a.expected()}")
        click.echo(f"    default: {s.default_text()}    handled by: {', '.join(s.handlers)}")
        if s.aliases:
            click.echo(f"    also spelled: {', '.join(':' + a for a in s.aliases)}")
