"""Mitsuba 3 scene builders: the built-in source, the mirror КЭ, the objective and the CCD.

Import Mitsuba only through :func:`scenes.variant.import_mitsuba`, which points drjit at a
working LLVM before drjit is loaded (see :mod:`scenes.variant`).
"""
