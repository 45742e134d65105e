"""``python -m vangogh_codegen``: the ``vangogh`` command."""

import sys

from vangogh_codegen.cli import main

sys.exit(main())
