"""The web console: a bridge between browsers and the graph (Foxglove WebSocket protocol).

Plain modules (no rclpy): ``policy`` (what a browser may publish and see, at what rates),
``validation`` (a browser's JSON message → a typed input, or a refusal with its reason),
``limits`` (rate limits, display throttles, the one driving browser), ``access`` (the
per-run token), ``front`` (the HTTP front door: page, static files, and the WebSocket
passed through to the Foxglove server after the token check), ``core`` (the bridge's
decisions). ``bridge_node`` wires them to DDS and foxglove-sdk.
"""
