"""Training and comparison scripts: ``python -m training.train``, ``python -m training.compare``,
``python -m training.pipeline`` (the README's main job)."""
