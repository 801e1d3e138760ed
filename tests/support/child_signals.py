"""For tests that signal a child process: the child must start with the default handlers.

A shell starts background jobs (`make test &`), `nohup` and some CI runners start commands
with SIGINT ignored; a child inherits SIG_IGN and Python keeps an inherited SIG_IGN, so a
test's Ctrl-C would be lost and the command would run to its end (issue 26).

    subprocess.Popen(cmd, preexec_fn=default_signals, ...)
"""
from __future__ import annotations

import signal


def default_signals() -> None:
    """preexec_fn: SIGINT and SIGTERM back to their default disposition in the child (Python
    then installs its KeyboardInterrupt handler for SIGINT at start-up)."""
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, signal.SIG_DFL)
