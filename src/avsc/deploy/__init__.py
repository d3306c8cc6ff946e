"""The controller outside the simulator, and in another process over UDP on loopback.

* :mod:`.controller`: :class:`avsc.Controller`, the law as one allocation-free step
  (built from a scenario's controller-side arrays; never imports the plant);
* :mod:`.protocol`: the versioned packet format and its checks (no plant);
* :mod:`.robot`: ``avsc robot``, the scenario's plant in real time (imports the plant);
* :mod:`.plants`: the plants it serves, the planar arm and a spatial arm in MuJoCo (robot side);
* :mod:`.drive`: ``avsc drive``, :class:`avsc.Controller` against the packets (never imports the plant);
* :mod:`.runlog`: both sides' run folders, in the format of ``avsc run``.
"""
