"""`python -m ehaco_ros` runs the file CLI."""

import sys

from ehaco_ros.cli import main

sys.exit(main())
