"""Fault injection (schedule, expectations, injector, relay node, report) and the reliability
trials.
"""
