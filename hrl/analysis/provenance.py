"""How the caches a page shows stand: the code that made them and the processors it ran on.

:func:`cache_table` and :func:`cache_brief` (made by the current code, or certified for it, as
:func:`hrl.engine.manifests.provenance` says), and :func:`made_on_table` (each cache's seeds by the
processor and instruction-set level that made them).
"""

from __future__ import annotations

import re

import pandas as pd

from hrl.analysis.common import PARAMETERS, label
from hrl.analysis.tables import whole
from hrl.engine import identity, manifests, store
from hrl.registry import get, sweeps


def cache_status(name: str) -> str:
    """How experiment or measurement ``name``'s cached seeds stand to the current code.

    "made by the current code", or how they were certified for it (which runs of which seeds
    were rerun exactly, against the cache or against the earlier code), as
    :func:`hrl.engine.manifests.provenance` says it.
    """
    job = get(name)
    return manifests.provenance(store.load_manifest(name), identity.identity(job),
                            "unit" if job.runs is None else "seed")


def cache_brief(names) -> str:
    """In a few words, how the caches ``names`` stand to the current code (the index's column).

    "current code", or "certified" with how: "every seed rerun" or "a sample rerun" (the first
    runs of every seed and one whole, the humanoid's), "as cached" or "as the earlier code
    reruns it" (a cache this machine could not reproduce); several at once are joined.
    """
    said = []
    for name in names:
        used = manifests.certifications_used(store.load_manifest(name),
                                         identity.identity(get(name)))
        ways = ["current code"] if used is None else sorted({
            "certified: " + ("a sample rerun" if c.get("runs") else "every seed rerun") + ", "
            + ("as cached" if c.get("against", "cache") == "cache" else
               "as the earlier code reruns it") for c in used})
        said += [way for way in ways if way not in said]
    return "; ".join(said) if said else "–"


def cache_table(names) -> pd.DataFrame:
    """A table for reading: each cache a page shows, its seeds, and how its code stands.

    ``names``: the experiments and measurements, in the order the page shows them.
    """
    rows, grouped = [], {}
    for name in names:
        sweep = sweeps.sweep_of(name)
        if sweep is not None:  # a sweep's points: one row for all of them
            grouped.setdefault(sweep, []).append(name)
            continue
        seeds = len(store.load_manifest(name)["seeds"])
        rows.append({"Results": label(name), "Experiments (units)": str(seeds),
                     "The code that made them": cache_status(name)})
    for sweep, points in grouped.items():
        s = sweeps.SWEEPS[sweep]
        over = ", ".join(PARAMETERS.get(k.split(".")[-1], k).removesuffix(" (m)")
                         for k, _ in s.grid)
        seeds = sum(len(store.load_manifest(n)["seeds"]) for n in points)
        status = sorted({cache_status(n) for n in points})
        rows.append({"Results": f"{label(s.base)}: {len(points)} points of the sweep over "
                                f"{over}", "Experiments (units)": str(seeds),
                     "The code that made them": "; ".join(status)})
    return pd.DataFrame(rows)


def processor_name(cpu: str | None) -> str:
    """A processor's name as a page prints it: "Intel(R) Xeon(R) Processor" is "Intel Xeon".

    Its model name without (R), (TM), "CPU" or "Processor"; "unknown" where there is none.
    """
    if not cpu:
        return "unknown"
    name = re.sub(r"\((R|TM)\)", "", cpu, flags=re.IGNORECASE)
    name = re.sub(r"\b(CPU|Processor)\b", "", name, flags=re.IGNORECASE)
    return " ".join(name.split()) or cpu


def made_on_counts(by_name: dict[str, dict]) -> pd.DataFrame:
    """How many seeds of each cache were made on each processor, at each level.

    ``by_name``: experiment name → its manifest. One row per experiment, processor (``cpu``:
    the seed's record's, older records the manifest's machine's) and level (``isa``: the
    record's, None where it does not name it), with ``seeds``, the count; in the order given,
    then most seeds first.
    """
    rows = []
    for name, manifest in by_name.items():
        counts: dict[tuple, int] = {}
        for record in manifest["seeds"].values():
            made = manifests.seed_machine(manifest, record)
            key = (made["cpu"], made["isa"])
            counts[key] = counts.get(key, 0) + 1
        for (cpu, isa), n in sorted(counts.items(),
                                    key=lambda c: (-c[1], c[0][0] or "", c[0][1] or "")):
            rows.append({"experiment": name, "cpu": cpu, "isa": isa, "seeds": n})
    frame = pd.DataFrame(rows, columns=["experiment", "cpu", "isa", "seeds"], dtype=object)
    frame["seeds"] = frame.seeds.astype(int)
    return frame.astype({"cpu": object, "isa": object}).where(frame.notna(), None)


def made_on_table(names, labels: dict | None = None) -> pd.DataFrame:
    """A table for reading: each cache's seeds by the processor and level that made them.

    As :func:`made_on_counts` counts them from the seeds' records (the level: the processor's
    instruction-set level, :func:`hrl.engine.machines.isa_level`). One row per cache (``labels``
    its names' labels, by default :func:`label`), its seeds in all, and one column per
    processor and level, "–" where none.
    """
    labels = labels or {}
    counts = made_on_counts({n: store.load_manifest(n) for n in names})
    where = (counts.groupby(["cpu", "isa"], dropna=False, sort=False).seeds.sum()
             .sort_values(ascending=False, kind="stable"))
    columns = {key: f"{processor_name(key[0])}, "
                    + (key[1] if isinstance(key[1], str) else "level not recorded")
               for key in where.index}
    rows = []
    for name in names:
        mine = counts[counts.experiment == name]
        row = {"Results": labels.get(name, label(name)), "Experiments": whole(mine.seeds.sum())}
        for (cpu, isa), column in columns.items():
            n = mine[(mine.cpu == cpu) & ((mine.isa == isa) if isinstance(isa, str)
                                          else mine.isa.isna())].seeds.sum()
            row[column] = whole(n) if n else "–"
        rows.append(row)
    return pd.DataFrame(rows, columns=["Results", "Experiments", *columns.values()])
