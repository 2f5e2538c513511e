"""The engine that runs every job: the runner, the cache under ``data/`` (manifests, code
identity, verification, recertification) and the command line.
"""
