"""The squeal prediction REST service (FastAPI); wraps :mod:`domain`, never the reverse."""
