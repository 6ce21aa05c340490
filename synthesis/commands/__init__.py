"""One module per ``python -m synthesis`` command: ``add_parser(subparsers, name)`` and ``run(args)``."""
