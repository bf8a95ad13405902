"""Absolute positioning from wheel encoders: integrators, error bounds, simulator, UMBmark."""
