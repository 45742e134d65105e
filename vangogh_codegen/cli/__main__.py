"""``python -m vangogh_codegen.cli``: the ``vangogh`` command."""

import sys

from vangogh_codegen.cli import main

sys.exit(main())
