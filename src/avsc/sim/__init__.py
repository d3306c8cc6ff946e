"""The digital loop: a scenario packed into arrays (:mod:`.models`), the compiled loop
(:mod:`.loop`), its plants (:mod:`.engines`), faults, and :func:`avsc.simulate`.

Kept free of imports: :mod:`.jitcache` must be installed before the first kernel is decorated.
"""
