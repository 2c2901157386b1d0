"""What is left to gain, on the validation suites: ``headroom`` (hindsight gains, a
scripted schedule, where IAE and TV accrue), ``frontier`` (the IAE-TV plot of tuned
classical gains against learned runs) and ``variants`` (the table of every learned
variant tried)."""
