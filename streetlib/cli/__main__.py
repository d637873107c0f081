import sys

from streetlib.cli import main

sys.exit(main())
