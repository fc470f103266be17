"""The ``slamkit`` command line: a thin typer wrapper over library functions (top layer)."""
