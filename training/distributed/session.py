"""Connecting to Ray for the sweep, the Ray path of ``training.tune`` and the parallel
comparison: Ray started embedded on this machine by default, a cluster by address.

Ray is the ``sweep`` extra (``pip install "auv-gym[sweep]"``); nothing outside
``training.distributed`` imports it.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator


def require_ray():
    """``ray`` (with Tune), or a SystemExit that says which extra installs it."""
    try:
        import ray
        import ray.tune  # noqa: F401  (Tune's own requirements: pandas, pyarrow, fsspec)
    except ImportError as err:
        raise SystemExit(f"this needs Ray Tune: pip install 'auv-gym[sweep]' ({err})") from err
    return ray


@contextlib.contextmanager
def ray_session(address: str | None = None, num_cpus: int | None = None) -> Iterator[object]:
    """Yields ``ray`` connected to a cluster: the running one if this process already
    initialized Ray (left running), else ``address`` (or ``RAY_ADDRESS``) joined, else
    Ray started here with ``num_cpus`` CPUs (default: all) and no dashboard; what this
    call started or joined it shuts down again."""
    ray = require_ray()
    if ray.is_initialized():
        yield ray
        return
    address = address or os.environ.get("RAY_ADDRESS")
    if address:
        if num_cpus is not None:
            raise SystemExit("--num-cpus applies to Ray started here, not to a cluster joined with --address")
        ray.init(address=address)
    else:
        ray.init(num_cpus=num_cpus, include_dashboard=False)
    try:
        yield ray
    finally:
        ray.shutdown()


def storage_uri(path: object) -> str:
    """Tune's ``storage_path``: a URI (``s3://``, ``gs://``, ...) as given, a local path
    made absolute (Tune requires that)."""
    from pathlib import Path

    text = str(path)
    return text if "://" in text else str(Path(text).expanduser().resolve())


def cluster_cpus(ray: object) -> int:
    """The CPUs of the connected cluster (at least 1)."""
    return max(1, int(ray.cluster_resources().get("CPU", 1)))  # type: ignore[attr-defined]
