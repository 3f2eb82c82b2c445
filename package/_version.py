"""The package's version: the one place it is written (``pyproject.toml`` reads it,
``[tool.setuptools.dynamic]``), so ``import avubench`` needs no ``importlib.metadata`` (0.2 s of a
command's start-up, issue 27)."""

__version__ = "0.1.0"
