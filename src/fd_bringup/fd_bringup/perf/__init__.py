"""Benchmarks of the graph and the batch engine, and the exchange floors they are measured against.
"""
