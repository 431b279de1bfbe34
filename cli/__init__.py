"""The ``pushctl`` command line (import name ``pushctl``; source folder ``cli/``)."""
