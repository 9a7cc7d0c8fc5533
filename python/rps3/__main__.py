"""``python -m rps3 …``: the command line (the same as the ``rps3`` script)."""

from .cli import main

raise SystemExit(main())
