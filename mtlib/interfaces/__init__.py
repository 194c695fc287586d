"""The interfaces layer: the command line, the notebook explorer, ``make reproduce``."""
