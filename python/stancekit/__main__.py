"""``python -m stancekit``: the ``stancekit`` command line (the same program as the binary)."""

from __future__ import annotations

import sys

from ._stancekit import run_cli


def main(argv: list[str] | None = None) -> int:
    """Runs the command line with ``argv`` (default: ``sys.argv[1:]``); returns the exit code:
    0 done, 1 a computation with no answer, 2 bad input or usage."""
    args = sys.argv[1:] if argv is None else list(argv)
    sys.stdout.flush()
    sys.stderr.flush()
    return run_cli(["stancekit", *args])


if __name__ == "__main__":
    sys.exit(main())
