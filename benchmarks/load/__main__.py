"""Run the load test of the planner node: ``python -m benchmarks.load [--calls 200] ...``."""

import sys

from benchmarks.load.run import main

sys.exit(main())
