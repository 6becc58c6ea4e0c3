"""The ``flexarm`` command line and figures (matplotlib); the physics lives in ``modal``."""
