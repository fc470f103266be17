"""Configuration: experiment files, validation with field paths, ``--set`` overrides."""
