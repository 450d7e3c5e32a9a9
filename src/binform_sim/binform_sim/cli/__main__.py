"""``python -m binform_sim.cli``: the binform command line."""

import sys

from binform_sim.cli import main

sys.exit(main())
