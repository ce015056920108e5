"""The ``oi`` command line."""
