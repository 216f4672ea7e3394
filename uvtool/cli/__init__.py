"""The click command-line interface. Thin: parses options, calls library functions."""
