"""The command line's ``KEY=VALUE`` (or rl-zoo3's ``KEY:VALUE``) assignments and Optuna search specs, parsed with
YAML values and nothing evaluated as code; a light module, so that bad arguments are refused before torch loads."""

from __future__ import annotations

import re
from collections.abc import Sequence
from typing import Any

from typer.core import TyperGroup

SEARCH_KINDS = ("loguniform", "uniform", "int", "choice")
SCIENTIFIC = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)[eE][+-]?\d+$")


def parse_assignments(items: Sequence[str], what: str, sep: str = "=") -> dict[str, Any]:
    """``["key=value", ...]`` (``sep``: ``"="``, or rl-zoo3's ``":"``) with YAML values (``gamma=0.9``,
    ``net_arch={pi: [64]}``; nothing is evaluated as code) as a mapping; a one-line error naming the bad item."""
    import yaml

    example = f"gamma{sep}0.9"
    out: dict[str, Any] = {}
    for item in items:
        key, found, value = item.partition(sep)
        if not found or not key.strip() or not value.strip():
            raise ValueError(f"{what} {item!r} is invalid: allowed KEY{sep}VALUE, e.g. {example}")
        try:
            parsed = yaml.safe_load(value)
            # YAML 1.1 reads 3e7 and 1.5e8 as strings (it wants 3.0e+7): a number in scientific notation is a number
            out[key.strip()] = float(parsed) if isinstance(parsed, str) and SCIENTIFIC.match(parsed) else parsed
        except yaml.YAMLError:
            raise ValueError(f"{what} {item!r} is invalid: its value is not YAML (a number, true, [..], {{..}})") from None
    return out


def parse_search(items: Sequence[str]) -> dict[str, tuple[str, list[Any]]]:
    """``["learning_rate=loguniform:1e-4:1e-2", "batch_size=choice:64,128"]`` as ``{name: (kind, args)}``."""
    import yaml

    space: dict[str, tuple[str, list[Any]]] = {}
    for item in items:
        key, sep, spec = item.partition("=")
        kind, _, rest = spec.partition(":")
        if not sep or kind not in SEARCH_KINDS or not rest:
            raise ValueError(
                f"--search {item!r} is invalid: allowed NAME=KIND:ARGS with KIND one of {SEARCH_KINDS}, e.g. "
                "learning_rate=loguniform:1e-4:1e-2 or batch_size=choice:64,128"
            )
        args: list[Any]
        if kind == "choice":
            args = [yaml.safe_load(a) for a in rest.split(",")]
        else:
            bounds = rest.split(":")
            if len(bounds) != 2:
                raise ValueError(f"--search {item!r} is invalid: {kind} takes LOW:HIGH")
            args = [int(a) for a in bounds] if kind == "int" else [float(a) for a in bounds]
            if not args[0] < args[1] or (kind == "loguniform" and args[0] <= 0):
                raise ValueError(f"--search {item!r} is invalid: allowed LOW < HIGH (and LOW > 0 for loguniform)")
        space[key.strip()] = (kind, args)
    return space


def parse_kwargs(items: Sequence[str], what: str) -> dict[str, Any]:
    """rl-zoo3's ``KEY:VALUE`` pairs (``--env-kwargs``, ``--hyperparams``), each value read as YAML."""
    return parse_assignments(items, what, sep=":")


MULTI_VALUE_FLAGS = ("--env-kwargs", "--hyperparams", "-params")


def spread_values(args: Sequence[str], flags: Sequence[str] = MULTI_VALUE_FLAGS) -> list[str]:
    """rl-zoo3's ``--env-kwargs a:1 b:2`` as ``--env-kwargs a:1 --env-kwargs b:2``, the form the command line parses:
    each ``KEY:VALUE`` word that follows one of ``flags`` gets the flag again; the first word that starts with ``-``
    or holds no ``:`` ends the run."""
    out: list[str] = []
    flag: str | None = None  # the multi-value flag whose values are being read
    fresh = False  # the flag itself was the last word: its first value needs no repeat
    for word in args:
        if flag is not None and not word.startswith("-") and ":" in word:
            out += [word] if fresh else [flag, word]
            fresh = False
            continue
        name = word.partition("=")[0]
        flag, fresh = (name, name == word) if name in flags else (None, False)
        out.append(word)
    return out


def parse_variants(items: Sequence[str]) -> dict[str, dict[str, Any]]:
    """``sb3-mat sweep --variant NAME:KEY=VALUE[,KEY=VALUE...]`` items as ``{name: overrides}``."""
    variants: dict[str, dict[str, Any]] = {}
    for item in items:
        name, sep, body = item.partition(":")
        if not sep or not name:
            raise ValueError(f"--variant {item!r} is invalid: allowed NAME:KEY=VALUE[,KEY=VALUE...], e.g. nstep3:n_steps=3")
        variants[name] = parse_assignments(body.split(","), "--variant")
    return variants


__all__ = [
    "MULTI_VALUE_FLAGS",
    "SEARCH_KINDS",
    "Commands",
    "parse_assignments",
    "parse_kwargs",
    "parse_search",
    "parse_variants",
    "spread_values",
]


class Commands(TyperGroup):
    """The commands, reading rl-zoo3's ``--env-kwargs a:1 b:2`` (several values after one flag) as well."""

    def parse_args(self, ctx: Any, args: list[str]) -> list[str]:  # ctx: click's Context (typer vendors click)
        return super().parse_args(ctx, spread_values(args))

    def format_commands(self, ctx: Any, formatter: Any) -> None:
        """Each command's first sentence in full, wrapped (click cuts it at one line, ending in '...')."""
        rows = [(name, cmd.get_short_help_str(limit=1000)) for name, cmd in self.commands.items() if not cmd.hidden]
        with formatter.section("Commands"):
            formatter.write_dl(rows)
