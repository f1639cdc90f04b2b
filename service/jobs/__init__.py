"""Simulation jobs: a store (the source of truth) and the Huey tasks that run them."""
