"""Command-line interface (click). Thin: parse, call the library, print, map errors to exit codes."""
