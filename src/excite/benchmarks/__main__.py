"""``python -m excite.benchmarks [NAME ...] [--readme]`` (see :mod:`excite.benchmarks.run`)."""

import sys

from .run import main

sys.exit(main())
