"""The one error type that means "your input is wrong", as opposed to "our code is wrong".

The CLI's error boundary (``benchmark.cli.main``) prints a :class:`UserError` as one line and exits
2; anything else is a bug, and keeps its traceback so that it can be reported and fixed. Settings
(``benchmark.config.ConfigError``), the results folder (``benchmark.store.StoreError``) and the
command line all raise subclasses of it. It stays a ``ValueError`` so that library callers that
catch ``ValueError`` keep working.
"""

from __future__ import annotations


class UserError(ValueError):
    """A mistake in the settings, the command line or the results folder; its message is one line."""
