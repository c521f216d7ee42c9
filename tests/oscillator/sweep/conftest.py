"""Session fixtures of the sweep's tests, registered here so that every module shares one value
(a fixture imported into two test modules would be two fixtures, each computed once)."""

from _support.cluster import cluster_address  # noqa: F401 (session fixture)
