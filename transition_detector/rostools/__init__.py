"""ROS-side tools that are not nodes: the demo, the ROS benchmarks, the parameter-file generator, ``echo``.

They start and watch the nodes of :mod:`transition_detector.nodes` (and may import them); nothing of the core
imports them: the command line (:mod:`transition_detector.cli`) loads each one inside the command that needs it.
"""
