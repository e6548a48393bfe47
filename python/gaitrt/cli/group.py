"""The `gaitrt` command group.

Errors: every `GaitrtError` (a bad file, option, model or stream) is one line on stderr in
command-line syntax and exit status 2, as click's own usage errors are; a run that went
through but produced nothing (a live stream that delivered no frame) exits 1; anything else
is a bug and keeps its traceback. Commands of other packages (gaitrt-train's `train` and
`evaluate`) join as entry points and are imported only when they run."""

from __future__ import annotations

import warnings

import click

from ..errors import GaitrtError, ReadError

EXIT_BAD_INPUT = 2  # a bad file, option, model or stream (click's usage errors use 2 too)
EXIT_FAILED_RUN = 1  # the run went through and produced nothing
EXIT_INTERRUPTED = 130  # Ctrl-C (128 + SIGINT), as a shell reports it


def _show_warning(message, category, filename, lineno, file=None, line=None) -> None:
    click.echo(f"gaitrt: warning: {message}", err=True)


PLUGIN_COMMANDS = "gaitrt.commands"  # entry-point group of commands other packages add (gaitrt-train: train, evaluate)
TRAINING_COMMANDS = {
    "train": "Train and score the models of an experiment config; export each to ONNX.",
    "evaluate": "Score an exported model (window or streaming ONNX) on the shared recordings.",
}
TRAINING_EXTRA = "pip install ./export (gaitrt-train, with PyTorch)"


def _plugins() -> dict:
    from importlib.metadata import entry_points

    return {ep.name: ep for ep in entry_points(group=PLUGIN_COMMANDS)}


def _needs_training_extra(name: str) -> click.Command:
    """`train`/`evaluate` without gaitrt-train: their help says what to install, running them says it too."""

    def run(args: tuple[str, ...]) -> None:
        raise click.UsageError(f"'{name}' needs the training extra: {TRAINING_EXTRA}")

    return click.Command(
        name, callback=run, params=[click.Argument(["args"], nargs=-1, type=click.UNPROCESSED)],
        help=f"{TRAINING_COMMANDS[name]}\n\nNeeds the training extra: {TRAINING_EXTRA}.",
        context_settings={"ignore_unknown_options": True},
    )


class _GaitrtCommands(click.Group):
    """The command group: gaitrt's errors as one line and exit status 2, and the commands of
    other packages (entry points in `PLUGIN_COMMANDS`) imported only when they run or their
    help is asked for, never at start-up."""

    def list_commands(self, ctx: click.Context) -> list[str]:
        return sorted(set(super().list_commands(ctx)) | set(_plugins()) | set(TRAINING_COMMANDS))

    def get_command(self, ctx: click.Context, name: str) -> click.Command | None:
        command = super().get_command(ctx, name)
        if command is not None:
            return command
        plugin = _plugins().get(name)
        if plugin is not None:
            return plugin.load()
        return _needs_training_extra(name) if name in TRAINING_COMMANDS else None

    def format_commands(self, ctx: click.Context, formatter: click.HelpFormatter) -> None:
        """The command list, the plugins' lines from `TRAINING_COMMANDS` (listing loads nothing)."""
        rows = []
        for name in self.list_commands(ctx):
            command = super().get_command(ctx, name)
            limit = formatter.width - 6 - len(name)
            text = command.get_short_help_str(limit) if command is not None else click.utils.make_default_short_help(TRAINING_COMMANDS.get(name, ""), limit)
            if command is None or not command.hidden:
                rows.append((name, text))
        if rows:
            with formatter.section("Commands"):
                formatter.write_dl(rows)

    def invoke(self, ctx: click.Context):
        try:
            with warnings.catch_warnings():
                warnings.showwarning = _show_warning
                return super().invoke(ctx)
        except GaitrtError as e:
            click.echo(f"gaitrt: {_message(e)}", err=True)
            ctx.exit(EXIT_BAD_INPUT)


@click.group(cls=_GaitrtCommands)
@click.version_option(package_name="gaitrt")
def main() -> None:
    """Real-time gait mode recognition from waist and foot motion capture."""



def _message(e: Exception) -> str:
    """An error as one line, its hints in command-line syntax."""
    return e.render("cli") if isinstance(e, ReadError) else str(e)

