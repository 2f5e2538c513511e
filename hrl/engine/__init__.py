"""The engine that runs every job, and the cache it writes under ``data/``.

Running: ``runner`` (which seeds, resume, signals), ``executors`` (where units run: here, local
workers, a dask cluster), ``writer`` (each finished seed into its folder). The cache: ``disk``
(its files, read and written safely), ``machines`` (where a result was made), ``manifests``
(their schema and the certification graph), ``seedfiles`` (rows and seed files),
``quarantines`` (what is set aside), ``admission`` (whether a cache may be used; ``verify``),
``store`` (the chapters' loaders). Code identity (``identity``), recertification
(``recertify``) and the command line (``cli``).
"""
