"""Subcommands of the ``texsim`` CLI; each module has ``add_parser`` and ``run``."""
