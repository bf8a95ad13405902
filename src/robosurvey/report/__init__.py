"""The report: one self-contained HTML page, ``results.json`` and the figures as PNG.

This package arranges results the library computes; it computes nothing itself.
"""
