"""Throughput benchmarks (`divrepro bench`), each beside its Stable-Baselines3 peer."""
