"""The command line's errors and stops: one line for what a user can get wrong, never a traceback, and SIGTERM
stopping a run as Ctrl-C does."""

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
        except (CliError, ValueError, OSError, KeyError, FloatingPointError) as err:
            message = err.args[0] if err.args else str(err)
            if isinstance(err, OSError) and err.strerror and not isinstance(err, FileNotFoundError):
                where = f" ({err.filename})" if err.filename else ""  # disk full, read-only, permissions
                message = f"{err.strerror[0].lower()}{err.strerror[1:]}{where}"
            typer.secho(f"error: {message}", err=True, fg=typer.colors.RED)
            raise typer.Exit(2) from None

    return wrapper  # type: ignore[return-value]


def check_run_args(
    episodes: int, eval_every: int, eval_episodes: int, checkpoint_every: int | None, threads: int | None
) -> None:
    """A training run's schedule, checked before anything heavy is imported: one-line ``ValueError``s."""
    if isinstance(episodes, bool) or not isinstance(episodes, int) or episodes < 1:
        raise ValueError(f"--episodes {episodes} is invalid: allowed an integer >= 1")
    if eval_every < 0 or (eval_every > 0 and eval_episodes < 1):
        raise ValueError(
            f"--eval-every {eval_every} --eval-episodes {eval_episodes} is invalid: allowed --eval-every 0 (no "
            "validation), or >= 1 with --eval-episodes >= 1"
        )
    every = 0 if checkpoint_every is None else checkpoint_every
    if isinstance(every, bool) or not isinstance(every, int) or every < 0:
        raise ValueError(f"--checkpoint-every {every} is invalid: allowed an integer >= 0 (0: no checkpoints)")
    check_threads(threads)


def check_threads(threads: int | None) -> None:
    if threads is not None and (isinstance(threads, bool) or threads < 1):
        raise ValueError(f"--threads {threads} is invalid: allowed an integer >= 1 (or leave it out: torch's default)")


def interrupt_on_sigterm() -> None:
    """A scheduler's (or ``kill``'s) SIGTERM stops training as Ctrl-C does: the run keeps what it learnt, and its
    ``status.yml`` says ``interrupted`` (SIGINT alone would not reach a job started in the background, which ignores it)."""
    import signal

    def interrupt(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, interrupt)
    if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
        signal.signal(signal.SIGINT, signal.default_int_handler)
