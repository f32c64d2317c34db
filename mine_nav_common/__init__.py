"""Helpers every mine-nav package may import, each with one home: config building with clear
errors (``options``), seeded random streams for compiled code (``streams``), named observation
fields (``layout``), angle wrapping (``angles``), atomic file writes (``atomic``), process pools
(``parallel``) and argument parsers that put the error first (``cli``). Depends on numpy and
numba only."""
