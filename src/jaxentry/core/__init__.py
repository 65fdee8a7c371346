"""Base layer: argument checks, the one validity definition per input, status codes.

Imports nothing else of jaxentry.
"""
