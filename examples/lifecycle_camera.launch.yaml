# A managed camera and a viewer; the lifecycle manager configures, then activates the camera,
# and on Ctrl-C deactivates, cleans up and shuts it down (in reverse order) before the nodes stop.
#   aiorobo launch examples/lifecycle_camera.launch.yaml
nodes:
  - node: lifecycle_camera.py:camera
    parameters: {rate: 20.0, device: /dev/video0}
  - node: lifecycle_camera.py:viewer
lifecycle:
  nodes: [/camera]
  autostart: true
  timeout: 10.0
