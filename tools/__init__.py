"""Development tools that are not part of the installed package: the pytest-benchmark regression gate."""
