"""robosurvey: mobile-robot surveying, absolute positioning from wheel encoders, and both."""

__version__ = "0.1.0"
