"""The thesis studies and their report, and the Monte Carlo ranking of controllers, on the batch
engine.
"""
