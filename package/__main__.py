"""``python -m avubench``: the same as the ``avubench`` command."""

import sys

from avubench.bench.cli import main

sys.exit(main())
