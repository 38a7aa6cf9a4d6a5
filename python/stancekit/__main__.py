"""``python -m stancekit``: runs the ``stancekit`` command line.

The command line is its own program (the Rust binary built from ``cli/``: ``cargo install --path
cli`` in the repository); the wheel holds the library only, so that the two shells stay apart.
This module finds the program (``$STANCEKIT_CLI``, else ``stancekit`` on ``PATH``) and runs it with
the arguments given, returning its exit code: 0 done, 1 a computation with no answer, 2 bad input
or usage (also when the program cannot be found).
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys


def find_cli() -> str | None:
    """The path of the ``stancekit`` program: ``$STANCEKIT_CLI`` if set, else ``stancekit`` on
    ``PATH``; ``None`` when neither exists."""
    explicit = os.environ.get("STANCEKIT_CLI")
    if explicit:
        return explicit if os.path.isfile(explicit) else None
    return shutil.which("stancekit")


def main(argv: list[str] | None = None) -> int:
    """Runs the command line with ``argv`` (default: ``sys.argv[1:]``) and returns its exit code."""
    args = sys.argv[1:] if argv is None else list(argv)
    program = find_cli()
    if program is None:
        print(
            "stancekit: the command-line program was not found: install it with"
            " `cargo install --path cli` from the stancekit repository, or set STANCEKIT_CLI"
            " to its path",
            file=sys.stderr,
        )
        return 2
    sys.stdout.flush()
    sys.stderr.flush()
    return subprocess.run([program, *args], check=False).returncode


if __name__ == "__main__":
    sys.exit(main())
