"""The batch engine: the graph's models stepped in one process, bit-identical to the graph, and
sweeps of it (local processes or Dask).
"""
