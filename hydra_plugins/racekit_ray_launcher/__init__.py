"""racekit's Hydra launcher for Ray (``hydra/launcher=racekit_ray``): each member of a ``-m`` sweep is one Ray task,
on a running cluster (``hydra.launcher.address=HEAD:PORT`` or ``auto``) or on a Ray started for the sweep.

Why not Hydra's own ``hydra-ray-launcher`` (1.2.2, the newest): it pins ``cloudpickle<3``, and cloudpickle 2.2.1
cannot read what cloudpickle 3 wrote (``Can't get attribute '_function_setstate'``), which includes the pickled
entries of every SB3 model saved before the downgrade; and it always passes ``object_store_memory`` to
``ray.init``, which Ray 2.x refuses when it connects to a running cluster. This one needs only ``ray`` (racekit's
``ray`` extra). Hydra imports this module on every start: it imports only Hydra; Ray is imported in ``launch``.
"""
