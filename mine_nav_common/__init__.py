"""Utilities every mine-nav package may import: config building with clear errors (``options``) and
seeded random streams for compiled code (``streams``). Depends on numpy and numba only."""
