"""Session fixtures of the report's tests, registered here so that every module shares one value
(a fixture imported into two test modules would be two fixtures, each computed once)."""

from _support.report_stage import interface_study  # noqa: F401 (session fixture)
