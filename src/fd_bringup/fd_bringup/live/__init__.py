"""The live view: a Foxglove WebSocket server of the graph's topics and the car drawn as markers.
"""
