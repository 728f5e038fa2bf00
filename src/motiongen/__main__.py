import sys

from motiongen.cli import main

sys.exit(main())
