"""ROS 2 actions: servers run goals as async generators, clients follow them as iterators.

The wire follows rcl_action: under ``<action>/_action/`` the services ``send_goal``,
``cancel_goal`` and ``get_result`` and the topics ``feedback`` and ``status`` (a transient-local
``GoalStatusArray`` published on every status change).

- :mod:`aiorobo.actions._fsm`: the goal state machine, a pure table;
- :mod:`aiorobo.actions._common`: endpoint names, QoS, goal ids and goal policies;
- :mod:`aiorobo.actions._server`: :class:`~aiorobo.ActionServer` (``node.create_action_server``);
- :mod:`aiorobo.actions._client`: :class:`~aiorobo.ActionClient` and its goal handles
  (``node.create_action_client``).

The public names are importable from :mod:`aiorobo`.
"""
