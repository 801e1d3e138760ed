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


# Ctrl-C at the worst moment, forced instead of hoped for: the first time the driver forks
# a pool worker (after the first run, which runs in the driver), a SIGINT lands inside
# fork's at-fork handlers, where Python used to swallow it ("Exception ignored in
# _releaseLock") and the study ran to its end with exit 0.
CTRL_C_AT_FORK = """
import os, signal, sys
# as at a terminal: a shell starts background jobs (`make test &`) with SIGINT ignored, which
# the child would inherit, and Python leaves an inherited SIG_IGN in place
signal.signal(signal.SIGINT, signal.default_int_handler)
fired = []
def ctrl_c():
    if not fired:
        fired.append(1)
        os.kill(os.getpid(), signal.SIGINT)
os.register_at_fork(after_in_parent=ctrl_c)
from sim.cli import main
sys.exit(main())
"""
