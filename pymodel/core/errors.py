"""The one exception class for bad user input, shared by every layer."""

from __future__ import annotations


class InputError(ValueError):
    """Bad user input (a file, an argument, a name): a one-line message; exit status 2 in the CLI."""
