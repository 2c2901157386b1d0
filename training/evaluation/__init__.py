"""What evaluates: ``policies`` (classical controllers, trained run folders and exports,
by ``--policy`` spec), ``rollout`` (one episode of a policy on a suite case and its
metrics), ``stats`` (bootstrap intervals, rliable-style aggregates), ``results`` (what a
comparison concludes), ``report`` (its markdown and plots), and the commands
``compare`` and ``video``."""
