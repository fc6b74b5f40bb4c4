"""Benchmark scripts that print tables; run each as a module: `python -m bench.NAME --help`."""
