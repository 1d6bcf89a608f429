"""The version of lkbench (the build reads it too: ``[tool.setuptools.dynamic]``)."""

__version__ = "0.2.0"
