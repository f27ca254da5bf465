"""``python -m wmm_pin.cli``."""

import sys

from wmm_pin.cli import main

sys.exit(main())
