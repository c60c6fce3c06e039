"""Shared building blocks: random streams, configs, networks, replay, the optimiser, the trainer."""
