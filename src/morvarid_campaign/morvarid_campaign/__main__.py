"""``python -m morvarid_campaign SPEC --out DIR ...``: the same as ``morvarid campaign``."""

import sys

from .cli import main

sys.exit(main())
