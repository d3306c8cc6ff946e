"""The ``avsc`` command line: a dispatcher (:mod:`.main`) and one module per study subcommand."""
from .main import EXIT_DIVERGED, EXIT_INTERRUPTED, EXIT_OK, EXIT_USAGE, CliError, build_parser, main, run_scenario_to_folder

__all__ = [
    "EXIT_DIVERGED", "EXIT_INTERRUPTED", "EXIT_OK", "EXIT_USAGE", "CliError", "build_parser", "main",
    "run_scenario_to_folder",
]
