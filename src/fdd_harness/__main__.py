"""``python -m fdd_harness``: the same as the ``fdd-harness`` console script."""

from fdd_harness.cli import main

raise SystemExit(main())
