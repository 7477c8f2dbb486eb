"""The rclpy half of the live tests, run by ROS 2's own python: ``python ros_side.py ROLE``.

Roles: ``server`` (AddTwoInts on /add_two_ints), ``client`` (calls it with 40+2, prints the
sum), ``nodes`` (prints the node names rclpy sees), ``listener`` (prints 3 messages of
/chatter), ``action_server`` / ``action_client`` (example_interfaces/action/Fibonacci on
/fibonacci, order 6).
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
        elif role == "action_server":
            from example_interfaces.action import Fibonacci
            from rclpy.action import ActionServer

            def execute(goal_handle):
                seq = [0, 1]
                for i in range(1, goal_handle.request.order):
                    seq.append(seq[i] + seq[i - 1])
                    feedback = Fibonacci.Feedback()
                    feedback.sequence = seq
                    goal_handle.publish_feedback(feedback)
                    time.sleep(0.05)
                goal_handle.succeed()
                result = Fibonacci.Result()
                result.sequence = seq
                print("EXECUTED", goal_handle.request.order, flush=True)
                return result

            ActionServer(node, Fibonacci, "fibonacci", execute)
            print("READY", flush=True)
            end = time.time() + 30
            while time.time() < end:
                rclpy.spin_once(node, timeout_sec=0.05)
        elif role == "action_client":
            from example_interfaces.action import Fibonacci
            from rclpy.action import ActionClient

            client = ActionClient(node, Fibonacci, "fibonacci")
            if not client.wait_for_server(timeout_sec=20):
                print("NO SERVER", flush=True)
                return
            feedback = []
            goal = Fibonacci.Goal()
            goal.order = 6
            future = client.send_goal_async(
                goal, feedback_callback=lambda f: feedback.append(list(f.feedback.sequence))
            )
            rclpy.spin_until_future_complete(node, future, timeout_sec=10)
            handle = future.result()
            print("ACCEPTED", handle.accepted, flush=True)
            result = handle.get_result_async()
            rclpy.spin_until_future_complete(node, result, timeout_sec=20)
            print("RESULT", list(result.result().result.sequence), flush=True)
            print("FEEDBACK", len(feedback) > 0, flush=True)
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
