"""What scales out on Ray (the ``sweep`` extra; nothing else imports Ray): ``session``
(Ray started here or a cluster joined), ``sweep`` (seeds x variants of ``train`` as
Ray Tune trials), ``tune`` (``training.tune --ray``) and ``compare``
(``training.compare --ray``)."""
