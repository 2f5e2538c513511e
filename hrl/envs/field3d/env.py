"""Stub."""
HumanoidField = None
