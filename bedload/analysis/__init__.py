"""Analyses of results; they know frames and contacts, never engines."""
