"""Plants other than the built-in one (:mod:`avsc.robot.plant`), selected by ``plant.engine``.

An engine advances the true arm between control samples; the controller side
(:func:`avsc.sim.loop.controller_sample`, :func:`avsc.sim.loop.log_sample`,
:func:`avsc.sim.loop.advance_controller_state`, :func:`avsc.sim.loop.check_state`) is
the same compiled code whatever the engine.
"""
