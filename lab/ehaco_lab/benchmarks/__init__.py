"""The benchmarks run by benchmarks/*.py (one module each, `main(argv)` its entry point); what
each measures and its figures are in benchmarks/README.md."""
