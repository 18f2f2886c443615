"""Repositories: functions that take a ``Session``, read or write nodes, flush, never commit."""
