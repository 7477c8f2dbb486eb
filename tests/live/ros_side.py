"""The rclpy half of the live tests, run by ROS 2's own python: ``python ros_side.py ROLE``.

Roles: ``server`` (AddTwoInts on /add_two_ints), ``client`` (calls it with 40+2, prints the
sum), ``nodes`` (prints the node names rclpy sees after 3 s), ``listener`` (prints 3 messages
of /chatter).
"""

import sys
import time

import rclpy
from example_interfaces.srv import AddTwoInts
from std_msgs.msg import String


def main(role):
    rclpy.init()
    node = rclpy.create_node("rclpy_" + role)
    try:
        if role == "server":

            def add(request, response):
                response.sum = request.a + request.b
                print("SERVED", request.a, request.b, flush=True)
                return response

            node.create_service(AddTwoInts, "add_two_ints", add)
            print("READY", flush=True)
            end = time.time() + 30
            while time.time() < end:
                rclpy.spin_once(node, timeout_sec=0.1)
        elif role == "client":
            client = node.create_client(AddTwoInts, "add_two_ints")
            if not client.wait_for_service(timeout_sec=20):
                print("NO SERVICE", flush=True)
                return
            future = client.call_async(AddTwoInts.Request(a=40, b=2))
            rclpy.spin_until_future_complete(node, future, timeout_sec=10)
            print("SUM", future.result().sum if future.result() else None, flush=True)
        elif role == "nodes":
            end = time.time() + 15
            while time.time() < end:
                rclpy.spin_once(node, timeout_sec=0.1)
                names = node.get_node_names_and_namespaces()
                if any(name == "aiorobo_talker" for name, _ in names):
                    break
            print("NODES", sorted(f"{ns.rstrip('/')}/{n}" for n, ns in names), flush=True)
        elif role == "listener":
            got = []
            node.create_subscription(String, "chatter", lambda m: got.append(m.data), 10)
            end = time.time() + 20
            while len(got) < 3 and time.time() < end:
                rclpy.spin_once(node, timeout_sec=0.1)
            for data in got[:3]:
                print("GOT", data, flush=True)
    finally:
        node.destroy_node()
        rclpy.shutdown()


if __name__ == "__main__":
    main(sys.argv[1])
