"""``python -m proxops``: the command line."""

from proxops.cli import main

raise SystemExit(main())
