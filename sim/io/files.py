"""Small file helpers every stage shares: atomic writes, YAML files with clear errors, and
plain values to write."""
from __future__ import annotations

import os
import struct
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np

from sim.base.errors import ConfigError


def plain(x: Any) -> Any:
    """Plain YAML-safe values (tuples -> lists, numpy -> python, mapping keys -> str)."""
    if isinstance(x, dict):
        return {str(k): plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [plain(v) for v in x]
    if isinstance(x, np.ndarray):
        return plain(x.tolist())
    if isinstance(x, np.generic):
        return x.item()
    return x


def _current_umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


# mkstemp creates its file 0600; a finished file gets the mode any new file gets (0644 with
# the usual umask 022), read once at import (os.umask can only be read by setting it)
_FILE_MODE = 0o666 & ~_current_umask()


@contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path beside `path` (hidden, named `.NAME.tmp-<pid>-<random>`) for a writer
    that takes a file name (Rerun, matplotlib, pyarrow): when the block succeeds the file
    replaces `path` in one rename, when it fails or a signal ends it the file is removed, so
    `path` is always the old file whole or the new one whole. A leftover of a process killed
    with SIGKILL is swept by the next one (sim.io.outdir.sweep_stale)."""
    import secrets  # start-up: loads secrets

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.parent / f".{path.name}.tmp-{os.getpid()}-{secrets.token_hex(4)}"
    try:
        yield tmp
        os.chmod(tmp, _FILE_MODE)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


@contextmanager
def atomic_file(path: str | Path, mode: str = "wb") -> Iterator[IO[Any]]:
    """A temporary file beside `path`: it replaces `path` when the block succeeds and is
    removed when it fails, so no reader ever sees a half-written file."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        # (mode is a run-time str: os.fdopen's overloads are by literal mode)
        with os.fdopen(fd, mode, **({} if "b" in mode else {"encoding": "utf-8"})) as fh:  # type: ignore[call-overload]
            yield fh
        os.chmod(tmp, _FILE_MODE)
        os.replace(tmp, path)
    except OSError as exc:
        Path(tmp).unlink(missing_ok=True)
        raise named_os_error(exc, path) from None
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def named_os_error(exc: OSError, path: str | Path) -> OSError:
    """`exc` naming `path` (the file being written) where it names none or a temporary file
    of ours: a write() on a full disk raises "No space left on device" with no file name, and
    the user's file is the one to name, not the hidden temporary beside it."""
    if exc.filename is not None and ".tmp" not in Path(str(exc.filename)).name:
        return exc
    return type(exc)(exc.errno, exc.strerror or str(exc), str(path))


def write_atomic(path: str | Path, data: bytes | str) -> None:
    """Write `data` (text is UTF-8 encoded) to `path` atomically."""
    with atomic_file(path, "wb") as fh:
        fh.write(data.encode("utf-8") if isinstance(data, str) else data)


# the PNG text chunk (tEXt) that says which robmot command drew a figure: a figure a command
# writes beside its output under a derived name (tune's FILE.png) replaces only its own
WRITER_KEY = "robmot-writer"


def png_writer(path: str | Path) -> str | None:
    """The WRITER_KEY text of a PNG file (None: not a PNG, or no such chunk)."""
    try:
        with open(path, "rb") as fh:
            if fh.read(8) != b"\x89PNG\r\n\x1a\n":
                return None
            while True:
                head = fh.read(8)
                if len(head) < 8:
                    return None
                length, kind = struct.unpack(">I4s", head)
                if kind in (b"IDAT", b"IEND") or length > 1 << 20:
                    return None     # text chunks come first; nothing of ours after that
                data = fh.read(length)
                fh.read(4)          # crc
                if kind == b"tEXt":
                    key, _, value = data.partition(b"\0")
                    if key.decode("latin-1") == WRITER_KEY:
                        return value.decode("latin-1")
    except OSError:
        return None


def safe_load(text: str) -> Any:
    """yaml.safe_load without aliases (*name): an alias bomb (billion laughs) expands to
    gigabytes when walked or printed; no robmot file needs one. A yaml.YAMLError names the
    line of the first alias."""
    import yaml  # optional: yaml (the testbed extra)

    class NoAliasLoader(yaml.SafeLoader):  # type: ignore[misc]  # yaml: no annotations
        def compose_node(self, parent: Any, index: Any) -> Any:
            if self.check_event(yaml.AliasEvent):
                raise yaml.composer.ComposerError(
                    None, None, "no aliases (*name): robmot files do not take them",
                    self.peek_event().start_mark)
            return super().compose_node(parent, index)

    loader = NoAliasLoader(text)
    try:
        return loader.get_single_data()
    finally:
        loader.dispose()


def read_yaml_file(path: str | Path, missing: str) -> tuple[Any, str]:
    """(data, text) of a YAML file; a missing, unreadable or malformed file is one ConfigError
    naming the file (and the YAML line). `missing` says what was expected instead."""
    import yaml  # optional: yaml (the testbed extra)

    where = str(path)
    try:
        text = Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(where, "<file>", missing) from None
    except OSError as exc:
        raise ConfigError(where, "<file>", f"a readable file ({exc.strerror or exc})") from None
    except UnicodeDecodeError:
        raise ConfigError(where, "<file>", "a UTF-8 text file") from None
    try:
        data = safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = f"line {mark.line + 1}" if mark is not None else "<file>"
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(where, f"<YAML {line}>", f"valid YAML ({problem})") from None
    return data, text
