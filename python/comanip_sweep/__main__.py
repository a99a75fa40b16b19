"""python -m comanip_sweep: see comanip_sweep.cli."""
import sys

from .cli import main

sys.exit(main())
