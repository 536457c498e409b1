"""What every ``phast`` command shares: consoles, exit codes, the style of errors.

Exit codes (docs/design.md §6): 0 success (warnings allowed), 1 invalid input (a tree, scene
or file that breaks a rule), 2 usage error (a missing file, a bad option), 130 interrupted.
Every error is one line ``phast COMMAND: error: MESSAGE`` on standard error — the command
line's own parse errors too, followed by where to find help — and never a traceback.
"""

from __future__ import annotations

import signal
import sys
import threading
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from importlib import import_module
from typing import Any, NoReturn

import typer
import typer.core
from rich.console import Console
from typer.core import TyperCommand, TyperGroup

from phast.printable import printable

# The click typer runs on: typer's own copy in recent versions, the click package before.
_CLICK = (getattr(typer.core, "_click", None) or getattr(typer.core, "click")).__name__  # noqa: B009
_errors: Any = import_module(f"{_CLICK}.exceptions")
_get_context: Any = import_module(f"{_CLICK}.globals").get_current_context
ClickException: Any = _errors.ClickException
UsageError: Any = _errors.UsageError
_NO_ARGS_IS_HELP: type[Exception] | tuple[()] = getattr(_errors, "NoArgsIsHelpError", ())

EXIT_OK, EXIT_INVALID, EXIT_USAGE, EXIT_INTERRUPTED = 0, 1, 2, 130
DISTRIBUTION = "phast-teleop"
"""The package PHAST is installed as (``pip install phast-teleop``)."""


def package_version() -> str:
    """The installed version of PHAST (``phast --version``)."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        return version(DISTRIBUTION)
    except PackageNotFoundError:  # run from a source tree that is not installed
        return "unknown (not installed)"


def _flag_type_shown(self: Any, ctx: Any) -> str | None:
    """An option's type in ``--help``: none for a flag, which takes no value (typer shows
    ``<bool>`` beside flags as if they took one)."""
    if getattr(self, "is_flag", False) or getattr(self, "count", False):
        return None
    return _TYPE_SHOWN(self, ctx)


_TYPE_SHOWN: Any = getattr(typer.core.TyperOption, "display_type_rich", None)
if _TYPE_SHOWN is not None:
    typer.core.TyperOption.display_type_rich = _flag_type_shown  # type: ignore[method-assign]

MAX_SEED = 2**32 - 1
"""Seeds are in [0, MAX_SEED] (what numpy's generators take; larger are refused as usage
errors, not wrapped)."""


class UserTextConsole(Console):
    """A console for text that holds user text (names, paths, file contents): no emoji codes
    (``:name:`` stays as written) and, for text printed without markup, every control and
    bidirectional-control character shown escaped (:func:`phast.printable.printable`). Text
    printed with markup must escape the user's parts itself (``rich.markup.escape``)."""

    def print(self, *objects: Any, markup: bool | None = None, **kwargs: Any) -> None:
        if markup is False:
            objects = tuple(printable(o) if isinstance(o, str) else o for o in objects)
        super().print(*objects, markup=markup, **kwargs)


def out_console() -> Console:
    console = UserTextConsole(soft_wrap=True, highlight=False, emoji=False)
    if not console.is_terminal:
        console.width = 200
    return console


def err_console() -> Console:
    return UserTextConsole(stderr=True, soft_wrap=True, highlight=False, emoji=False)


def say(message: str, *, err: bool = False, end: str = "\n") -> None:
    """Print a line of plain text holding user text, control characters escaped."""
    print(printable(message), end=end, file=sys.stderr if err else sys.stdout)


def _command_path() -> str:
    ctx = _get_context(silent=True)
    return ctx.command_path if ctx is not None else "phast"


def usage(message: str) -> Exception:
    """A usage error (exit 2) of the running command, to raise."""
    return UsageError(message, ctx=_get_context(silent=True))


def fail(message: str, code: int = EXIT_INVALID) -> NoReturn:
    """Say what is wrong with the input and exit with ``code`` (1: invalid input)."""
    print(printable(f"{_command_path()}: error: {message}"), file=sys.stderr)
    raise typer.Exit(code)


STOP_SIGNALS = tuple(getattr(signal, name) for name in ("SIGTERM", "SIGHUP")
                     if hasattr(signal, name))
"""The signals that stop a command as Ctrl-C does: whatever it writes is closed properly (a
recording gets its summary and footer, a sweep keeps its finished trials)."""


_received: list[str] = []


def _stop(signum: int, frame: object) -> None:
    # Once: a second signal must not cut short the cleanup the first one started.
    if _received:
        return
    _received.append(signal.Signals(signum).name)
    raise KeyboardInterrupt(_received[-1])


@contextmanager
def stop_signals_interrupt() -> Iterator[None]:
    """While the block runs (in the main thread), SIGTERM and SIGHUP raise
    :class:`KeyboardInterrupt` as SIGINT does; the previous handlers come back after."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {sig: signal.signal(sig, _stop) for sig in STOP_SIGNALS}
    try:
        yield
    finally:
        for sig, handler in previous.items():
            signal.signal(sig, handler)


class PhastGroup(TyperGroup):
    """The ``phast`` command group: errors in one style, exit codes as documented. SIGTERM
    and SIGHUP interrupt a command as Ctrl-C does (exit 130, everything closed)."""

    def main(self, args: Sequence[str] | None = None, prog_name: str | None = None,
             complete_var: str | None = None, standalone_mode: bool = True,
             windows_expand_args: bool = True, **extra: Any) -> Any:
        try:
            with stop_signals_interrupt():
                rv = super().main(args=args, prog_name=prog_name or "phast",
                                  complete_var=complete_var, standalone_mode=False,
                                  windows_expand_args=windows_expand_args, **extra)
            code = rv if isinstance(rv, int) else EXIT_OK
        except _NO_ARGS_IS_HELP as exc:
            exc.show()  # type: ignore[attr-defined]
            code = exc.exit_code  # type: ignore[attr-defined]
        except ClickException as exc:
            err: Any = exc
            ctx = err.ctx if isinstance(exc, UsageError) else None
            path = ctx.command_path if ctx is not None else "phast"
            print(printable(f"{path}: error: {err.format_message()}"), file=sys.stderr)
            if ctx is not None:
                print(f"Try '{path} --help' for help.", file=sys.stderr)
            code = err.exit_code
        except typer.Abort:
            print("phast: interrupted", file=sys.stderr)
            code = EXIT_INTERRUPTED
        if _received:
            print(f"phast: stopped by {_received[0]}", file=sys.stderr)
            _received.clear()
            code = EXIT_INTERRUPTED
        if standalone_mode:
            sys.exit(code)
        return code


def variadic(*names: str) -> type[TyperCommand]:
    """A command class whose options ``names`` take one or more values after one flag, as in
    ``--trees a.xml b.xml`` (also ``--trees a.xml --trees b.xml``)."""

    class Variadic(TyperCommand):
        def parse_args(self, ctx: Any, args: list[str]) -> list[str]:
            return super().parse_args(ctx, _expand(args, names, ctx))

    return Variadic


def optional_value(**defaults: str) -> type[TyperCommand]:
    """A command class whose options take an optional value: ``--groot`` alone means
    ``--groot 1667`` when ``groot="1667"`` is given. A value is the next argument when it is a
    number (a port), so ``--groot TREE`` still reads ``TREE`` as the argument."""
    flags = {f"--{name.replace('_', '-')}": value for name, value in defaults.items()}

    class OptionalValue(TyperCommand):
        def parse_args(self, ctx: Any, args: list[str]) -> list[str]:
            return super().parse_args(ctx, _fill_defaults(args, flags))

    return OptionalValue


def _fill_defaults(args: list[str], flags: dict[str, str]) -> list[str]:
    out: list[str] = []
    i = 0
    while i < len(args):
        arg = args[i]
        out.append(arg)
        i += 1
        if arg == "--":
            out.extend(args[i:])
            break
        if arg in flags and (i >= len(args) or not args[i].isdigit()):
            out.append(flags[arg])
    return out


def _expand(args: list[str], names: Sequence[str], ctx: Any) -> list[str]:
    out: list[str] = []
    i = 0
    while i < len(args):
        arg = args[i]
        i += 1
        if arg == "--":
            out.extend(args[i - 1:])
            break
        if arg not in names:
            out.append(arg)
            continue
        values = []
        while i < len(args) and not args[i].startswith("-"):
            values.append(args[i])
            i += 1
        if not values:
            raise UsageError(f"Option '{arg}' requires at least one value.", ctx=ctx)
        for v in values:
            out.extend((arg, v))
    return out
