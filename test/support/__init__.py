"""Helpers shared by the tests (scenes), imported as ``support.*`` (pytest ``pythonpath``)."""
