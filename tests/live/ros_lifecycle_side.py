"""The rclpy half of the live lifecycle tests, run by ROS 2's own python:
``python ros_lifecycle_side.py [SECONDS] [FAIL]``.

An ``rclpy.lifecycle`` managed node ``/camera`` whose hooks print ``HOOK <name>`` and succeed
(``FAIL`` names a hook that returns FAILURE instead); it publishes ``~/transition_event`` as
rcl_lifecycle does. It spins for SECONDS (default 60), then exits.
"""

import sys
import time

import rclpy
from rclpy.lifecycle import LifecycleNode, TransitionCallbackReturn


class Camera(LifecycleNode):
    def __init__(self, failing):
        super().__init__("camera")
        self.failing = failing

    def _hook(self, name):
        print("HOOK", name, flush=True)
        if name == self.failing:
            return TransitionCallbackReturn.FAILURE
        return TransitionCallbackReturn.SUCCESS

    def on_configure(self, state):
        return self._hook("configure")

    def on_activate(self, state):
        return self._hook("activate")

    def on_deactivate(self, state):
        return self._hook("deactivate")

    def on_cleanup(self, state):
        return self._hook("cleanup")

    def on_shutdown(self, state):
        return self._hook("shutdown")


def main(seconds, failing):
    rclpy.init()
    node = Camera(failing)
    print("READY", flush=True)
    end = time.time() + seconds
    try:
        while time.time() < end:
            rclpy.spin_once(node, timeout_sec=0.1)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    main(
        float(sys.argv[1]) if len(sys.argv) > 1 else 60.0, sys.argv[2] if len(sys.argv) > 2 else ""
    )
