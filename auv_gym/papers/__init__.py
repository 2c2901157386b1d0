"""Reproductions of the source papers' examples: ``python -m auv_gym.papers a --out DIR``."""
