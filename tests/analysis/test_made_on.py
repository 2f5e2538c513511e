"""Tests of the count of each cache's seeds by the processor and level that made them."""

from hrl.analysis import provenance, tables


def manifests():
    return {
        "3d-flat": {"machine": {"cpu": "AMD EPYC", "isa": "x86-64-v3"}, "seeds": {
            "0": {"cpu": "Intel(R) Xeon(R) Processor"}, "1": {"cpu": "Intel(R) Xeon(R) Processor"},
            "2": {"cpu": "AMD EPYC", "isa": "x86-64-v3"}, "3": {"cpu": "AMD EPYC"}}},
        # records that name no processor: the manifest's machine made them
        "3d-discovery-pose": {"machine": {"cpu": "Intel(R) Xeon(R) Processor"},
                              "seeds": {"0": {}, "1": {}}},
    }


def test_processor_names_lose_their_trademarks():
    assert provenance.processor_name("Intel(R) Xeon(R) Processor") == "Intel Xeon"
    assert (provenance.processor_name("Intel(R) Xeon(R) CPU E5-2680 v4 @ 2.40GHz")
            == "Intel Xeon E5-2680 v4 @ 2.40GHz")
    assert provenance.processor_name("AMD EPYC") == "AMD EPYC"
    assert provenance.processor_name(None) == "unknown"


def test_seeds_are_counted_by_processor_and_level():
    counts = provenance.made_on_counts(manifests())
    assert [tuple(r) for r in counts.itertuples(index=False)] == [
        ("3d-flat", "Intel(R) Xeon(R) Processor", None, 2),
        ("3d-flat", "AMD EPYC", None, 1),
        ("3d-flat", "AMD EPYC", "x86-64-v3", 1),
        ("3d-discovery-pose", "Intel(R) Xeon(R) Processor", None, 2)]


def test_the_table_has_a_row_per_cache_and_a_column_per_processor_and_level(monkeypatch):
    from hrl.engine import store

    monkeypatch.setattr(store, "load_manifest", lambda name: manifests()[name])
    table = provenance.made_on_table(["3d-flat", "3d-discovery-pose"],
                                     {"3d-discovery-pose": "Field pose, h = 2.5 m"})
    assert list(table.columns) == ["Results", "Experiments", "Intel Xeon, level not recorded",
                                   "AMD EPYC, level not recorded", "AMD EPYC, x86-64-v3"]
    assert table.values.tolist() == [["Flat (3D)", "4", "2", "1", "1"],
                                     ["Field pose, h = 2.5 m", "2", "2", "–", "–"]]
    assert "| Flat (3D)" in tables.markdown(table)  # every cell is text
