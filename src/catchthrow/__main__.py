"""`python -m catchthrow`: the command line (catchthrow/cli.py)."""

import os
import sys

from catchthrow.cli import main

os.environ.setdefault("PYTHONUNBUFFERED", "1")
sys.exit(main())
