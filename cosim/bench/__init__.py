"""Benchmarks: `cosim bench` and its parts (timing, solvers, the DAQP peer)."""
