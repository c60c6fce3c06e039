"""Shared building blocks: random streams, configs, networks, replay, optimiser, the trainer base."""
