"""Training pipeline: ``python -m train`` (see train/__main__.py)."""
