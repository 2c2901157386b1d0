"""Benchmarks: ``python -m auv_gym.bench`` (see BENCHMARKS.md)."""
