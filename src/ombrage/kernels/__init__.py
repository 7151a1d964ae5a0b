"""Every numba kernel of ombrage, and nothing else: plain arrays in, preallocated arrays out.

Each kernel has a slow pure-Python twin in ``tests/reference.py`` and a parity test.
"""
