"""The manifest: its schema, each seed's record, and the certification graph.

``manifest.json`` holds the config, package versions, machine, dates and wall times; per seed
the code identity that made it (:mod:`hrl.engine.identity`), the processor, its instruction-set
level and the package versions it ran with (:func:`replay_note`), and the checksums of its rows
and of its seed file; the modules behind each identity (``identities``); and the
certifications that a change of code kept the results (``certifications``, made by
:mod:`hrl.engine.recertify`), through which a seed stays valid for later code
(:func:`certified`, :func:`stale_seeds`).
"""

from __future__ import annotations

import functools
import re
import shlex
import subprocess
from pathlib import Path

from hrl.engine import disk, machines


def seed_identity(record: dict) -> str:
    """The code identity that made a seed (``source_sha256``: a byte hash of earlier code)."""
    code = record.get("code") or {}
    return str(code.get("identity") or code.get("source_sha256") or "?")


def certified(manifest: dict, current: str) -> set[str]:
    """The identities the manifest's certifications lead to ``current`` (``current`` too)."""
    reach, changed = {current}, True
    edges = [(c.get("from"), c.get("to")) for c in manifest.get("certifications", [])]
    while changed:
        changed = False
        for a, b in edges:
            if b in reach and a not in reach:
                reach.add(a)
                changed = True
    return reach


def stale_seeds(manifest: dict, current: str) -> dict[int, str]:
    """The seeds the manifest lists whose identity does not reach ``current``, each with it."""
    ok = certified(manifest, current)
    return {s: seed_identity(r) for s, r in sound_records(manifest).items()
            if seed_identity(r) not in ok}


def certifications_used(manifest: dict, current: str) -> list[dict] | None:
    """The certifications that lead a sound cache's seeds to ``current``.

    None where every seed is the current code's own. A certification by a sample (its first
    runs) is left out where one by every seed whole leads from the same code to the same; and
    where certifications into ``current`` reran every seed whole against the cache, they alone
    are used: the current code itself gave every cached row, whatever the chain before them.
    """
    made = {seed_identity(r) for r in manifest.get("seeds", {}).values()}
    if made <= {current}:
        return None
    reach = certified(manifest, current)
    used = [c for c in manifest.get("certifications", []) if c.get("to") in reach]
    last = [c for c in used if c.get("to") == current and not c.get("runs")
            and c.get("against", "cache") == "cache"]
    stale = {seed_key(k) for k, r in manifest.get("seeds", {}).items()
             if seed_identity(r) != current}
    if last and stale <= {int(s) for c in last for s in c.get("seeds", [])}:
        return last
    whole = {(c["from"], c["to"]) for c in used if not c.get("runs")}
    return [c for c in used if not c.get("runs") or (c["from"], c["to"]) not in whole]


def certified_by(c: dict, unit: str = "seed") -> str:
    """What a certification reran: "all 30 seeds whole", "2 of 12 seeds whole, the rest to run 5".

    ``unit``: "seed", or "unit" for a measurement's.
    """
    seeds, full = c.get("seeds") or [], c.get("seeds_in_full") or []
    if not c.get("runs"):
        return f"all {len(seeds)} {unit}s whole" if seeds else f"every {unit} whole"
    return f"{len(full)} of {len(seeds)} {unit}s whole, the rest to run {c['runs']}"


def provenance(manifest: dict, current: str, unit: str = "seed") -> str:
    """How a sound cache's seeds stand to the current code, in a few words for a reader.

    ``unit``: what its seeds are called (:func:`certified_by`).
    """
    used = certifications_used(manifest, current)
    if used is None:
        return "made by the current code"
    parts = []
    for c in used:
        how = ("as cached" if c.get("against", "cache") == "cache" else
               f"as the earlier code (commit {c.get('baseline_commit', '?')[:7]}) reruns them "
               f"on one machine ({c.get('machine', {}).get('cpu', '?')}; the cache was made on "
               f"{manifest.get('machine', {}).get('cpu', 'another')})")
        parts.append(f"by {certified_by(c, unit)}, rerun exactly {how} ({c.get('date', '?')[:10]})")
    return "certified for the current code " + "; ".join(parts)


#: Versions a seed records that do not change its numbers: the code identity is the same under
#: every supported Python (:mod:`hrl.engine.identity`), and the cached numbers with it.
SAME_ANYWHERE = ("python",)


#: The README's section on which machines replay a cache, and how to compare a rerun.
REPLAY_SECTION = "Which machines replay the cache"


def replay_note(manifest: dict, name: str, isa: str | None = None,
                versions: dict | None = None) -> str | None:
    """One line where this machine may not replay a cache's seeds bit for bit; None if it does.

    Names the seeds made on another class of machine (:func:`replay_class`) or with other
    versions of the packages both this machine and the seed's record have, and what this
    machine has. ``isa`` and ``versions`` are this machine's (:func:`machine`,
    :func:`package_versions` by default). A record without ``isa`` (from before records held
    it) says nothing of its level; one without ``packages`` is taken to have the manifest's.
    Where either level is not known nothing is said of it. Not a problem of the cache: a note
    beside ``hrl verify``'s verdict.
    """
    isa = machines.machine().get("isa") if isa is None else isa
    versions = machines.package_versions() if versions is None else versions
    fallback = manifest.get("packages") if versions_like(manifest.get("packages")) else {}
    groups: dict[tuple, list[int]] = {}
    for seed, record in sound_records(manifest).items():
        made_isa = record.get("isa")
        level = (made_isa if made_isa and isa
                 and machines.replay_class(made_isa) != machines.replay_class(isa) else None)
        made = record.get("packages", fallback)
        differ = tuple(sorted((k, v) for k, v in made.items()
                              if k in versions and versions[k] != v and k not in SAME_ANYWHERE))
        if level or differ:
            groups.setdefault((level, record.get("cpu") if level else None, differ),
                              []).append(seed)
    if not groups:
        return None
    parts, names, levels = [], set(), False
    for (level, cpu, differ), seeds in sorted(groups.items(), key=lambda g: min(g[1])):
        where = f" on {level}" + (f" ({cpu})" if cpu else "") if level else ""
        made_with = " with " + ", ".join(f"{k} {v}" for k, v in differ) if differ else ""
        parts.append(f"{seeds_named(seeds)} {'was' if len(seeds) == 1 else 'were'} made"
                     f"{where}{made_with}")
        names |= {k for k, _ in differ}
        levels = levels or level is not None
    here_with = ", ".join(f"{k} {versions[k]}" for k in sorted(names))
    here = (f"this machine is {isa}" + (f" with {here_with}" if here_with else "") if levels
            else f"this machine has {here_with}")
    first = min(min(seeds) for seeds in groups.values())
    return (f"note: {'; '.join(parts)}; {here}: a rerun here may differ in the last digits; "
            f"rerunning a seed (`hrl run {shlex.quote(name)} --seeds {first} --out /tmp/check`) "
            f"and comparing its rows with the cache's is the test (README, "
            f"\"{REPLAY_SECTION}\")")


#: The largest seed: numpy's generators take any, but a seed past it is no experiment of ours.
MAX_SEED = 2**31 - 1


SEED_PATTERN = re.compile(r"0|[1-9][0-9]{0,9}")


def seed_key(key) -> int | None:
    """The seed a manifest's key names ("0" to "2147483647", ASCII digits, no leading zero)."""
    if isinstance(key, str) and SEED_PATTERN.fullmatch(key) and int(key) <= MAX_SEED:
        return int(key)
    return None


_TEXT = {"type": "string"}


_DIGEST = {"type": "string", "pattern": "^[0-9a-f]{64}$"}


_VERSIONS = {"type": "object", "additionalProperties": _TEXT}


_SEEDS = {"type": "array", "items": {"type": "integer", "minimum": 0, "maximum": 2**31 - 1}}


#: The schema every manifest is read against (JSON Schema, draft 2020-12): the fields the runner
#: writes, each of its type. A seed's record has its own (:data:`RECORD_SCHEMA`), so that one
#: malformed record costs that seed alone. A new field is validated by declaring it here.
MANIFEST_SCHEMA = {
    "type": "object",
    "required": ["seeds", "config"],
    "properties": {
        "seeds": {"type": "object"},
        "config": {"type": "object"},
        "columns": {"type": "array", "items": _TEXT, "uniqueItems": True,
                    "prefixItems": [{"const": "seed"}, {"const": "run"}], "minItems": 2},
        "certifications": {"type": "array", "items": {
            "type": "object", "required": ["from", "to"],
            "properties": {"from": _TEXT, "to": _TEXT, "date": _TEXT, "against": _TEXT,
                           "baseline_commit": _TEXT, "machine": {"type": "object"},
                           "runs": {"type": ["integer", "null"], "minimum": 1},
                           "seeds": _SEEDS, "seeds_in_full": _SEEDS}}},
        "identities": {"type": "object", "additionalProperties": _VERSIONS},
        "experiment": _TEXT, "description": _TEXT, "packages": _VERSIONS,
        "machine": {"type": "object"}, "updated": _TEXT, "sweep": _TEXT,
        "jobs": {"type": "integer", "minimum": 1}, "wall_seconds": {"type": "number"},
    },
}


#: The schema of one seed's record in a manifest's ``seeds``.
RECORD_SCHEMA = {
    "type": "object",
    "required": ["runs", "rows_sha256", "npz_sha256", "code"],
    "properties": {
        "runs": {"type": "integer", "minimum": 1},
        "rows_sha256": _DIGEST, "npz_sha256": _DIGEST,
        "npz_bytes": {"type": "integer", "minimum": 1, "maximum": disk.MAX_FILE_BYTES},
        "code": {"type": "object", "anyOf": [
            {"required": ["identity"], "properties": {"identity": _TEXT}},
            {"required": ["source_sha256"], "properties": {"source_sha256": _TEXT}}]},
        "isa": {"type": ["string", "null"], "minLength": 1},
        "packages": _VERSIONS,
        "cpu": {"type": ["string", "null"]},
        "wall_seconds": {"type": "number", "minimum": 0},
    },
}


_WHAT = {"columns": "distinct names beginning with 'seed', 'run'",
         "certifications": "an object leading from one code identity to another ('from' and "
                           "'to')",
         "identities": "an object of module names and their digests",
         "code": "naming the code identity that made it",
         "rows_sha256": "a SHA-256 in hexadecimal", "npz_sha256": "a SHA-256 in hexadecimal",
         "runs": "a whole number >= 1",
         "npz_bytes": f"a size in bytes from 1 to {disk.MAX_FILE_BYTES}",
         "isa": "the name of an instruction-set level",
         "packages": "an object of package names and their versions"}


def _json_type(value) -> str:
    return {dict: "an object", list: "an array", str: "a string", bool: "a boolean",
            type(None): "null"}.get(type(value), "a number")


@functools.cache
def _validator(which: str):
    import jsonschema

    schema = {"manifest": MANIFEST_SCHEMA, "record": RECORD_SCHEMA}[which]
    jsonschema.Draft202012Validator.check_schema(schema)
    return jsonschema.Draft202012Validator(schema)


def _schema_problem(value, which: str) -> tuple[list, str] | None:
    """Where ``value`` first breaks schema ``which`` (the path to the field) and what it is."""
    errors = sorted(_validator(which).iter_errors(value),
                    key=lambda e: (len(e.absolute_path), list(map(str, e.absolute_path))))
    if not errors:
        return None
    error = errors[0]
    if error.validator == "required":
        missing = next(f for f in error.validator_value if f not in error.instance)
        return list(error.absolute_path), f"has no field {missing!r}"
    return list(error.absolute_path), _json_type(error.instance)


def manifest_problem(manifest, path: Path) -> str | None:
    """What makes a manifest unusable as a whole, naming the file and the field; None if sound.

    Checked against :data:`MANIFEST_SCHEMA`; a seed's own record is checked by
    :func:`record_problem`.
    """
    found = _schema_problem(manifest, "manifest")
    if found is None:
        return None
    where, what = found
    if not where:
        return (f"{path} {what}" if what.startswith("has no field")
                else f"{path} holds {what}, not an object of fields")
    field, what = where[0], _WHAT.get(where[0], "of its type")
    if len(where) > 1 and field != "columns":
        item = f"item {where[1]}" if isinstance(where[1], int) else f"key {where[1]!r}"
        return f"{path}: field {field!r}, {item}, is not {what}"
    value = manifest[field]
    shown = f"{value!r}" if field == "columns" and isinstance(value, list) else _json_type(value)
    return f"{path}: field {field!r} is {shown}, not {what}"


def record_problem(key, record) -> str | None:
    """What is malformed in the record of seed ``key`` in a manifest's ``seeds``; None if sound."""
    if seed_key(key) is None:
        return (f"its key {key!r} is not a seed number (0 to {MAX_SEED} in ASCII digits, "
                "without leading zeros)")
    found = _schema_problem(record, "record")
    if found is None:
        return None
    where, what = found
    if what.startswith("has no field"):
        return f"its field {what.split()[-1]} is missing"
    if not where:
        return f"its record is {what}, not an object"
    field = where[0]
    value = record.get(field)
    return (f"its field {field!r} is {value!r}, not {_WHAT.get(field, 'of its type')}"
            if not isinstance(value, (dict, list)) else
            f"its field {field!r} is not {_WHAT.get(field, 'of its type')}")


def versions_like(value) -> bool:
    """Whether ``value`` is as :func:`package_versions` gives: package names to versions."""
    return isinstance(value, dict) and all(isinstance(k, str) and isinstance(v, str)
                                           for k, v in value.items())


def seed_machine(manifest: dict, record: dict) -> dict:
    """The machine a seed's record names: its processor (``cpu``) and level (``isa``).

    ``cpu``: the record's, older records the manifest's machine's, "unknown" where neither names
    it; ``isa``: None where the record does not name it (made before records held it).
    """
    return {"cpu": record.get("cpu") or manifest.get("machine", {}).get("cpu") or "unknown",
            "isa": record.get("isa")}


def sound_records(manifest: dict) -> dict[int, dict]:
    """The seeds of a manifest whose records are well formed, by seed number."""
    return {int(k): r for k, r in manifest.get("seeds", {}).items() if not record_problem(k, r)}


def read_manifest(path: Path) -> dict:
    """A manifest read and checked against the schema (:func:`manifest_problem`).

    A ``CacheError`` names the file and the field if it cannot be read or is malformed.
    """
    manifest = disk.read_json(path)
    problem = manifest_problem(manifest, path)
    if problem:
        raise disk.CacheError(problem)
    return manifest


def committed_manifest(path: Path) -> dict | None:
    """The manifest at ``path`` as the checkout's last commit holds it, if that one is sound."""
    path = Path(path)
    try:
        got = subprocess.run(["git", "show", f"HEAD:./{path.name}"], cwd=path.parent,
                             capture_output=True, check=False, timeout=60)
    except (OSError, subprocess.SubprocessError):
        return None
    if got.returncode != 0 or len(got.stdout) > disk.MAX_FILE_BYTES:
        return None
    try:  # read as the working copy's is (parse_json): a damaged commit is no better
        manifest = disk.parse_json(got.stdout.decode())
    except (UnicodeDecodeError, ValueError):
        return None
    return None if manifest_problem(manifest, path) else manifest


def config_additions(cached, current, path: str = "") -> dict | None:
    """The fields ``current`` adds to the ``cached`` configuration, where it only adds.

    By dotted path, each with its value: ``{"agent.ties": "random"}`` where the library gained a
    field since the cache was made; ``{}`` where the two are equal; None where a field of
    ``cached`` changed or went, which no rerun can vouch for.
    """
    if isinstance(cached, dict) and isinstance(current, dict):
        added = {}
        for key, value in cached.items():
            inner = (config_additions(value, current[key], f"{path}{key}.")
                     if key in current else None)
            if inner is None:
                return None
            added.update(inner)
        added.update({f"{path}{k}": v for k, v in current.items() if k not in cached})
        return added
    if isinstance(cached, list) and isinstance(current, list) and len(cached) == len(current):
        added = {}
        for i, (a, b) in enumerate(zip(cached, current, strict=True)):
            inner = config_additions(a, b, f"{path.rstrip('.')}[{i}].")
            if inner is None:
                return None
            added.update(inner)
        return added
    return {} if cached == current else None


def fields_text(added: dict) -> str:
    """The fields a configuration gained, as ``key = value`` by key."""
    return ", ".join(f"{k} = {v!r}" for k, v in sorted(added.items()))


def seeds_named(seeds) -> str:
    """"seed 3" or "seeds 0-4, 7": the word agrees with how many."""
    seeds = sorted(seeds)
    return f"seed{'s' if len(seeds) != 1 else ''} {seed_ranges(seeds)}"


def seed_ranges(seeds) -> str:
    """Seeds as short ranges: 0-4, 7."""
    seeds, parts = sorted(seeds), []
    for s in seeds:
        if parts and s == parts[-1][1] + 1:
            parts[-1][1] = s
        else:
            parts.append([s, s])
    return ", ".join(f"{a}" if a == b else f"{a}-{b}" for a, b in parts)
