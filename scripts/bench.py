#!/usr/bin/env python3
"""The benchmark: `python scripts/bench.py` (the same as `jsbadapt bench`)."""

import sys

from jsbadapt.bench import main

sys.exit(main())
