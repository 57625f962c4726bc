"""The one exception a case raises when it cannot be built here."""


class Skip(Exception):
    """This case cannot be built here; the message says why (e.g. a model file is missing)."""
