"""The ledger: every printed number holds its declared status (tolerance tests)."""

import pytest

from replication import ledger, published
from replication.ledger import check_ledger, load_declared

DECLARED = load_declared()
PRINTED_IDS = (
    sorted(published.RESULTS)
    + sorted(published.INPUTS)
    + sorted(published.CLAIMS)
    + sorted(f"audit.{i}" for i in published.CLAIMS)
    + sorted(f"audit.{i}" for i in published.RESULTS if i.split(".")[0] in ("hinf", "level"))
)


def test_every_printed_number_has_a_row_and_a_declared_status(results):
    ids = [r["id"] for r in results["ledger"]]
    assert sorted(ids) == sorted(PRINTED_IDS)
    assert set(DECLARED) == set(ids)
    assert len(published.RESULTS) == 4 + 20 + 6 + 3


@pytest.mark.parametrize("rid", PRINTED_IDS)
def test_row_holds_declared_status(results, rid):
    row = next(r for r in results["ledger"] if r["id"] == rid)
    declared = DECLARED[rid]
    assert row["status"] == declared["status"], row["reason"]
    if declared["status"] == "reproduced":
        if "claim." in rid:
            assert row["reproduced"] <= row["tolerance"]
        else:
            assert row["rel_error"] <= row["tolerance"]
            assert row["reproduced"] == pytest.approx(row["published"], rel=row["tolerance"])
    else:
        assert row["reason"], "a deviating row needs a reason"
        assert row["reproduced"] == pytest.approx(declared["reference"], rel=declared["rtol"])


def test_status_follows_tolerance(results):
    for r in results["ledger"]:
        if isinstance(r["published"], float):
            assert r["rel_error"] == pytest.approx(abs(r["reproduced"] - r["published"]) / abs(r["published"]) if r["published"] else abs(r["reproduced"]))
            assert (r["status"] == "reproduced") == (r["rel_error"] <= r["tolerance"])


def test_check_detects_a_changed_number(results):
    rows = [dict(r) for r in results["ledger"]]
    assert check_ledger(rows) == []
    row = next(r for r in rows if r["id"] == "gamma_opt.MJC")
    row["reproduced"] *= 1.01
    problems = check_ledger(rows)
    assert len(problems) == 1 and problems[0].startswith("gamma_opt.MJC")
    row["reproduced"], row["status"] = 20.0, "reproduced"
    assert check_ledger(rows)[0].startswith("gamma_opt.MJC: status reproduced")


def test_every_number_is_verified(results):
    checks = results["verification"]
    assert checks and all(c["passed"] for c in checks)
    quantities = {c["quantity"] for c in checks}
    for q in ("designs.RC.gamma_opt", "designs.SDH.gamma_opt.folded", "designs.SDH.gamma_opt.open", "designs.MJC.gamma_opt"):
        assert q in quantities
    for name in ("RC", "SDH", "MJC"):
        assert f"stochastic_level.{name}" in quantities and f"published_gains.stochastic_level.{name}" in quantities
        for mode in ("folded", "open"):
            assert f"deterministic_hinf.{name}.{mode}" in quantities
    gamma_checks = [c for c in checks if c["quantity"].endswith("gamma_opt") or ".gamma_opt." in c["quantity"] and "yw" not in c["quantity"]]
    assert all(c["agreement"] <= 1e-4 for c in gamma_checks if c["kind"] != "bound")


def test_designs_achieve_their_design_levels(results):
    d = results["designs"]
    for mode in ("folded", "open"):
        assert results["deterministic_hinf"]["SDH"][mode] <= d["SDH"]["gamma_design"][mode]
        assert results["deterministic_hinf"]["RC"][mode] <= d["RC"]["gamma_design"]
        assert d["SDH"]["gamma_opt"][mode] <= results["deterministic_hinf"]["SDH"][mode]
    assert results["stochastic_level"]["MJC"] <= d["MJC"]["gamma_design"]
    assert d["RC"]["K"]["folded"] == d["RC"]["K"]["open"]
    assert d["RC"]["gamma_opt"] >= max(d["SDH"]["gamma_opt"].values())


def test_claim_rows_use_the_declared_effort_measure(results):
    """The ledger's effort claims are judged by published.EFFORT_MEASURE; the other measures are judged beside it."""
    assert published.EFFORT_MEASURE in published.EFFORT_MEASURES
    rows = {r["id"]: r for r in results["ledger"]}
    for gains, prefix in (("designs", ""), ("published_gains", "audit.")):
        default = ledger.claim_measurements(results, gains)
        assert default == ledger.claim_measurements(results, gains, published.EFFORT_MEASURE)
        verdicts = ledger.effort_verdicts(results, gains)
        assert [v["measure"] for v in verdicts] == list(published.EFFORT_MEASURES)
        assert [v["default"] for v in verdicts].count(True) == 1
        for v in verdicts:
            measured = ledger.claim_measurements(results, gains, v["measure"])
            for cid in ledger.EFFORT_CLAIMS:
                assert v[cid]["value"] == measured[cid]
                assert v[cid]["holds"] == ledger.claim_holds(cid, measured[cid])
                if v["default"]:
                    row = rows[prefix + cid]
                    assert row["reproduced"] == pytest.approx(measured[cid], rel=1e-12)
                    assert (row["status"] == "reproduced") == v[cid]["holds"]
        assert default["effort"]["elevon_energy"] == ledger.claim_measurements(results, gains, "elevon_energy")["claim.mjc_less_effort"]
    # the measures differ where it matters: with the Note's printed gains MJC's peak elevon is well below the others'
    printed = ledger.claim_measurements(results, "published_gains", "elevon_peak_deg")
    assert printed["claim.mjc_less_effort"] < 0.7
    # the reason for the default: the common trim deflection is most of every design's elevon energy
    for study in (results["simulation"], results["published_gains"]["simulation"]):
        for design in ("RC", "SDH", "MJC"):
            m = study["durations"][design]["0.1"]
            assert m["elevon_deviation_energy"] < 0.5 * m["elevon_energy"]
    with pytest.raises(KeyError, match="no effort measure"):
        ledger.claim_measurements(results, "designs", "elevon_volume")


def test_a_deviating_effort_row_states_its_measure_and_the_others(results):
    row = next(r for r in results["ledger"] if r["id"] == "claim.mjc_less_effort")
    label = published.EFFORT_MEASURES[published.EFFORT_MEASURE].split(",")[0]
    assert label in row["published"] and "trim deflection is the same for every design" in row["published"]
    if row["status"] == "deviates":
        for key in published.EFFORT_MEASURES:
            if key != published.EFFORT_MEASURE:
                assert published.EFFORT_MEASURES[key].split(",")[0] in row["reason"]
