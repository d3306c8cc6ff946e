"""The control law and everything it may see: the criterion, the reference, the obstacles' motion.

Nothing here imports the plant (:mod:`avsc.robot.plant`) or a true dynamic parameter: the
paper's law is model-free, and a model-based baseline gets its own estimated model.
"""
