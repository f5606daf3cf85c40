"""The fdsim commands that are not a node or a library of their own: demo, run, report, regress.
"""
