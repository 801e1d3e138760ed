"""Errors the user caused: the CLI prints them as one line and exits non-zero."""
from __future__ import annotations

import os
import reprlib
from typing import Any


class UserError(Exception):
    """Bad input from the user (file, field, argument). Printed as one line, exit code 2."""


def _short_repr(value: object) -> str:
    """repr cut to a line: a huge (or alias-shared) value must not become a huge message."""
    r = reprlib.Repr()
    r.maxlevel, r.maxlist, r.maxdict, r.maxtuple, r.maxset = 3, 6, 6, 6, 6
    r.maxstring = r.maxother = r.maxlong = 80
    return r.repr(value)


class ConfigError(UserError):
    """A scenario/study/config file is wrong: names the file, the field and what was expected."""

    def __init__(self, where: str, field: str, expected: str, got: Any = None) -> None:
        self.where, self.field, self.expected = where, field, expected
        msg = f"{where}: field '{field}': expected {expected}"
        if got is not None:
            msg += f", got {_short_repr(got)}"
        super().__init__(msg)


class InputFormatError(UserError):
    """A data file (KITTI layout, calib, poses) is malformed: names the file and line."""

    def __init__(self, path: str | os.PathLike[str], line: int | None, problem: str) -> None:
        self.path, self.line, self.problem = str(path), line, problem
        loc = f"{path}:{line}" if line is not None else f"{path}"
        super().__init__(f"{loc}: {problem}")


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised in the main thread like Ctrl-C (sim.cli), so that every clean stop
    path (study workers ended, temporary folders removed) runs for it too."""
