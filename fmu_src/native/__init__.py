"""The native FMUs: Numba kernels compiled to objects, linked with a C FMI 2.0 glue (docs/native.md)."""
