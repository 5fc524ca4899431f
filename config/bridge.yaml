# The web console's bridge (isle_academy_ros/console): browsers ↔ the graph over the
# Foxglove WebSocket protocol. Closed by default: localhost only, a per-run token.
bridge:
  ros__parameters:
    host: 127.0.0.1       # 0.0.0.0 only together with https (a headset on the LAN)
    port: 8780            # 0: any free port
    https: false          # true: HTTPS/WSS with a self-signed certificate made on first use
    cert_dir: ""          # "" = ~/.cache/isle_academy_ros/console_tls
    token: ""             # "" = a new random token per run
    url_file: ""          # write the URL (with the token) to this file, mode 600
