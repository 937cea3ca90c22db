"""Compiled kernels (numba, cached on disk). Imported only on first use, never by ``import shaketable``."""
