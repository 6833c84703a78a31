import sys

from dexlaunch.cli import main

sys.exit(main())
