"""Interoperation with other ground systems: F Prime's dictionary, sequences and logs.

Nothing here imports F Prime's packages: the formats are written and read by this code
alone, and the tests check them against fprime-gds's own loaders and ``fprime-seqgen``
(the optional ``[fprime]`` extra).
"""
