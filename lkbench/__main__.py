"""``python -m lkbench`` is the same as the ``lkbench`` command.

For ``-m`` Python puts the current directory first on ``sys.path``; lkbench imports no
plugin from there unless told to (README: PYTHONPATH), so that entry is dropped once
lkbench itself is imported.
"""

import os
import sys

from lkbench.cli import main

if sys.path and sys.path[0] in ("", os.getcwd()):
    del sys.path[0]
main()
