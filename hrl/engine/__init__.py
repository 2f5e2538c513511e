"""The engine that runs every job.

The runner, the cache under ``data/`` (manifests, code identity, verification,
recertification) and the command line.
"""
