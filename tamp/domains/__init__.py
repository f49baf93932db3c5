"""The task domains, one package each (stack/: the UR5 blocks task, navigate/: a mobile base in a yard).

The contract a domain fills in and the registry that finds domains by name live in `tamp.registry`.
"""
