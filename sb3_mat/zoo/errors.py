"""The command line's errors: one line for what a user can get wrong, never a traceback."""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

import typer

F = TypeVar("F", bound=Callable[..., Any])


class CliError(Exception):
    """An error reported to the user as one line, without a traceback."""


def one_line_errors(fn: F) -> F:
    """Turn the errors a user can cause (bad values, missing files) into one clear line and exit code 2."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except (CliError, ValueError, FileNotFoundError, KeyError, FloatingPointError) as err:
            message = err.args[0] if err.args else str(err)
            typer.secho(f"error: {message}", err=True, fg=typer.colors.RED)
            raise typer.Exit(2) from None

    return wrapper  # type: ignore[return-value]

