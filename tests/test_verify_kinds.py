"""Check kinds: independent evidence counted apart from design constraints re-checked on the same model.

The restated checks are the ones the issue names: the band contains the first mode, the strain-loop
gain and phase margins and the pole damping floor (design's own constraints on the same model), and
the two "finite" checks (a bounded torque keeps every simulation of a stable design finite).
"""

from __future__ import annotations

import json

import pytest

from verify_sabotage_sets import checks_by_name, params_file, verify

RESTATED = {"linear.filter_band_contains_first_mode", "linear.strain_gain_margin_db",
            "linear.strain_phase_margin_deg", "linear.min_damping_ratio",
            "free_motion.fl-vb-psmc.finite", "robustness.all_finite"}


def test_kind_is_validated_and_serialised():
    from fltune.stages.verify.checks import KINDS, Check, check_max
    assert KINDS == ("simulation", "linear", "certificate", "restated")
    assert check_max("x", 1.0, 2.0, "m", kind="linear").to_dict()["kind"] == "linear"
    assert check_max("x", 1.0, 2.0).to_dict()["kind"] == "simulation"
    with pytest.raises(ValueError):
        Check("x", 1.0, 2.0, True, kind="evidence")


def test_verdict_line_counts_independent_and_restated_apart():
    from fltune.stages.verify.checks import check_max, check_min, counts, verdict_line
    checks = [check_max("a", 3, 2), check_max("b", 1, 2, kind="linear"), check_min("c", 1, 2),
              check_max("d", 1, 2, kind="restated"), check_max("e", 1, 2, kind="restated")]
    assert verdict_line(checks) == \
        "verify: FAILED (2 of 3 independent checks failed; 2 design constraints re-checked, all hold)"
    ok = [checks[1], checks[3]]
    assert verdict_line(ok) == \
        "verify: PASSED (1 of 1 independent checks passed; 1 design constraint re-checked, all hold)"
    # a restated check still fails the verdict (a hand-edited set), counted on its own side
    bad = [checks[1], check_max("d", 3, 2, kind="restated")]
    assert verdict_line(bad) == \
        "verify: FAILED (1 of 1 independent checks passed; 1 design constraint re-checked, 1 fail)"
    c = counts(checks)
    assert c["independent"] == {"passed": 1, "total": 3} and c["restated"] == {"passed": 2, "total": 2}
    assert sum(v["total"] for v in c["by_kind"].values()) == len(checks)


def test_json_kinds_counts_and_verdict_on_the_design():
    _, d = verify("none", "full")
    kinds = {c["name"]: c["kind"] for c in d["checks"]}
    assert {n for n, k in kinds.items() if k == "restated"} == RESTATED
    assert set(kinds.values()) <= {"simulation", "linear", "certificate", "restated"}
    assert all(kinds[n] == "simulation" for n in kinds if n.split(".")[0] in ("free_motion", "collision",
                                                                               "human_push")
               and n not in RESTATED)
    assert kinds["linear.joint_phase_margin_deg"] == "linear" and kinds["robustness.min_damping_ratio"] == "linear"
    ind = [c for c in d["checks"] if c["kind"] != "restated"]
    res = [c for c in d["checks"] if c["kind"] == "restated"]
    assert d["counts"]["independent"] == {"passed": sum(c["passed"] for c in ind), "total": len(ind)}
    assert d["counts"]["restated"] == {"passed": sum(c["passed"] for c in res), "total": len(res)}
    n_fail = len(ind) - sum(c["passed"] for c in ind)
    head = (f"{n_fail} of {len(ind)} independent checks failed" if n_fail else
            f"{len(ind)} of {len(ind)} independent checks passed")
    assert d["verdict"].startswith(f"verify: {'PASSED' if d['passed'] else 'FAILED'} ({head}; "
                                   f"{len(res)} design constraints re-checked")


def test_restated_check_fails_a_hand_edited_set_and_the_cli_prints_the_verdict():
    from click.testing import CliRunner
    from fltune.cli.main import main
    _, d = verify("band_3x", "full")
    c = checks_by_name(d)
    assert c["linear.filter_band_contains_first_mode"]["passed"] is False
    assert d["passed"] is False
    assert d["verdict"].endswith("design constraints re-checked, 1 fail)")
    r = CliRunner().invoke(main, ["verify", str(params_file("band_3x")), "--scenario", "free_motion",
                                  "--time-scale", "0.3"], catch_exceptions=False)
    assert r.exit_code == 1
    last = r.stdout.strip().splitlines()[-1]   # the verdict ends the summary on stdout
    assert last.startswith("verify: FAILED (") and "independent checks" in last and "re-checked, 1 fail)" in last
    assert json.loads(json.dumps(d["counts"]))["restated"]["total"] == len(RESTATED)


def test_docs_table_lists_every_check_with_its_kind():
    """docs/verify.md "Every check": one row per check verify produces, with the kind the JSON gives."""
    import re
    from pathlib import Path
    from test_verify_sabotage import FAILING
    from verify_sabotage_sets import CONFIGS
    text = (Path(__file__).parents[1] / "docs" / "verify.md").read_text(encoding="utf-8")
    section = text[text.index("## Every check"):]
    section = section[:section.index("\n\n", section.index("|---|"))]
    rows = dict(re.findall(r"^\| `([^`]+)` \| (\w+) \|", section, flags=re.M))
    kinds = {}
    for cfg in CONFIGS:
        kinds.update({c["name"]: c["kind"] for c in verify("none", cfg)[1]["checks"]})
    assert rows == kinds
    assert set(rows) == set(FAILING)
