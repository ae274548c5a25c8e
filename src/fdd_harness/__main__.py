"""``python -m fdd_harness`` and the ``fdd-harness`` console script: the command line
(:func:`fdd_harness.cli.main`), imported inside an interrupt guard, so a Ctrl-C that lands
while its modules load is an interrupt before the command started (exit 130, one line)."""

import sys


def main() -> int:
    try:
        from fdd_harness.cli import main as command_line
    except KeyboardInterrupt:
        print("fdd-harness: interrupted before it started", file=sys.stderr)
        return 130
    return command_line()


if __name__ == "__main__":
    raise SystemExit(main())
