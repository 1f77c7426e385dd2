"""The one error type users see: the CLI prints its message on one line and exits non-zero."""


class BvqError(Exception):
    """A user-facing failure (bad input, impossible config, missing tool); never a bug."""
