"""Files: writing them so that an interrupted or failed write never leaves a half-written file nor loses the old one,
and reading untrusted ones within bounds (zip members checked before they are inflated, YAML without aliases)."""

from __future__ import annotations

import os
import tempfile
import zipfile
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from pathlib import Path
from typing import Any

# The one cap on what a file we read may inflate to, all its zip members together (a checkpoint, a replay buffer).
MAX_INFLATED_BYTES = 4 * 2**30
MAX_YAML_BYTES = 2**20  # a run folder's yml records are a few kB


def short_repr(value: Any, limit: int = 80) -> str:
    """``repr(value)``, cut to ``limit`` characters: what an error message shows of an untrusted value."""
    text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def check_zip_sizes(path: str | os.PathLike, limits: Mapping[str, int] | None = None) -> None:
    """Refuse a zip (a checkpoint, an ``.npz``) before anything is inflated: by the sizes its own directory declares
    (which ``zipfile`` enforces while reading), its members together at most :data:`MAX_INFLATED_BYTES`, and with
    ``limits`` each member at most its limit, a member not in ``limits`` refused. One-line ``ValueError``s."""
    with zipfile.ZipFile(path) as archive:
        members = archive.infolist()
    total = 0
    for info in members:
        name = info.filename
        if name.startswith(("/", "\\")) or "\\" in name or ".." in name.split("/") or ":" in name:
            raise ValueError(
                f"{path} holds an entry named {short_repr(name)}, a path outside the archive: allowed plain names "
                "(as 'data', 'policy.pth'); the file was crafted or damaged"
            )
        if limits is not None:
            if info.filename not in limits:
                allowed = ", ".join(sorted(limits))
                raise ValueError(f"{path} holds an entry {short_repr(info.filename)}: allowed only {allowed}")
            if info.file_size > limits[info.filename]:
                raise ValueError(
                    f"{path}: its entry {info.filename!r} inflates to {info.file_size} bytes: allowed at most "
                    f"{limits[info.filename]} for this model"
                )
        total += info.file_size
    if total > MAX_INFLATED_BYTES:
        raise ValueError(f"{path} inflates to {total} bytes: allowed at most {MAX_INFLATED_BYTES} (MAX_INFLATED_BYTES)")


def safe_yaml(text: str, what: str) -> Any:
    """YAML as plain data: ``safe_load`` without aliases (an alias bomb is a few hundred bytes), ``what`` named in
    the error. Raises ``yaml.YAMLError`` subclasses, as ``yaml.safe_load``."""
    import yaml

    class NoAliases(yaml.SafeLoader):
        def compose_node(self, parent: Any, index: Any) -> Any:
            if self.check_event(yaml.AliasEvent):
                mark = self.peek_event().start_mark
                raise yaml.composer.ComposerError(None, None, f"{what} uses a YAML alias (*name): not allowed", mark)
            return super().compose_node(parent, index)

    return yaml.load(text, Loader=NoAliases)


def read_text_bounded(path: str | os.PathLike, limit: int = MAX_YAML_BYTES) -> str:
    """A text file of at most ``limit`` bytes; a larger one is a one-line ``ValueError``."""
    with open(path, "rb") as f:
        raw = f.read(limit + 1)
    if len(raw) > limit:
        raise ValueError(f"{path} is larger than {limit} bytes: allowed a record of at most {limit} bytes")
    return raw.decode("utf-8", errors="replace")


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; once the block ends without an error, rename it over ``path``.

    The rename is atomic on POSIX: a reader sees the old file or the new one, never part of one. On an error
    (or an interrupt) the temporary file is removed and ``path`` is left as it was."""
    final = Path(path)
    final.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{final.name}.", suffix=".tmp", dir=final.parent)
    os.close(fd)
    try:
        yield Path(tmp)
        os.replace(tmp, final)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)


__all__ = [
    "MAX_INFLATED_BYTES", "MAX_YAML_BYTES", "atomic_path", "check_zip_sizes", "read_text_bounded", "safe_yaml", "short_repr",
]  # fmt: skip
