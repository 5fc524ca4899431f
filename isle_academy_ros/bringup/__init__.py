"""Composing a session from the package's parts and running it.

- :mod:`.graph`: the node graph as data (executables, parameter files, start order);
- :mod:`.composition`: the cores of a session built from the same ``config/*.yaml`` files
  and defaults the nodes read, for any executor;
- :mod:`.cli`: ``bringup``, every node its own process over DDS;
- :mod:`.lockstep`: the same composition stepped headless on one simulated clock;
- :mod:`.cohort_engines`: the two executors as the ``cohort`` study's session engines.

This is the top of the import graph: nothing below it imports it.
"""
__all__ = ['graph', 'composition', 'cli', 'lockstep', 'cohort_engines']
