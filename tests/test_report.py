import json
import re
import shutil
import subprocess

import pytest

from robosurvey.cli import main


@pytest.fixture(scope="module")
def report_dir(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    (out / "notes.txt").write_text("mine")  # a user's file in the folder must survive
    assert main(["report", "--quick", "--out", str(out), "--quiet"]) == 0
    return out


@pytest.fixture(scope="module")
def results(report_dir):
    return json.loads((report_dir / "results.json").read_text())


def cli_json(capsys, *argv):
    assert main([*argv, "--json", "-"]) == 0
    return json.loads(capsys.readouterr().out)


def test_report_writes_its_files_and_leaves_others(report_dir, results):
    assert (report_dir / "notes.txt").read_text() == "mine"
    html = (report_dir / "index.html").read_text()
    names = re.findall(r'<figure id="([^"]+)">', html)
    for expected in (
        "fig1_3_paths_5x6",
        "fig4_grid",
        "fig5_objects",
        "fig6_strips",
        "fig7_traversal",
        "fig8_chassis",
        "fig9_left_turn",
        "fig10_flowchart",
        "fig11_probability_5x6",
        "fig12_probability_8x8",
        "bound",
        "umbmark_real",
        "umbmark_simulated",
    ):
        assert expected in names
    for name in names:
        assert (report_dir / f"{name}.png").read_bytes()[:4] == b"\x89PNG"
    assert "Table 1 (regenerated)" in html and "Table 2 (regenerated)" in html
    assert not list(report_dir.glob(".*.tmp"))
    verdicts = {c["verdict"] for c in results["claims"]}
    assert verdicts <= {"holds", "fails", "partly"} and len(results["claims"]) >= 10


def test_report_numbers_equal_the_commands(capsys, results):
    survey = cli_json(
        capsys, "survey", "--rows", "5", "--cols", "6", "--trials", "4000", "--seed", "1"
    )
    assert results["surveying"]["5x6"] == survey
    bound = cli_json(capsys, "odometry", "bound")
    for key in ("paper_constants", "corrected"):
        assert results["bound"][key]["emax_m"] == bound[key]["emax_m"]
    square = cli_json(capsys, "odometry", "square")
    assert results["square"]["methods"] == square["methods"]
    umbmark = cli_json(
        capsys,
        "umbmark",
        "simulate",
        "--ed",
        "1.001",
        "--eb",
        "0.995",
        "--turns",
        "pivot",
        "--seed",
        "1",
    )
    mine = results["umbmark"]["one wheel, no noise"]
    assert mine["before"] == umbmark["before"] and mine["after"] == umbmark["after"]
    # the table's row of the same case comes from the campaign umbmark-simulated
    (row,) = [c for c in results["umbmark"]["simulated"] if c["case"] == "one wheel, no noise"]
    assert row["emax_syst_before_m"] == umbmark["before"]["emax_syst_m"]
    assert row["emax_syst_after_m"] == umbmark["after"]["emax_syst_m"]
    # and the square sweep (the campaign planner-sweep) equals `survey` on the same area
    swept = cli_json(capsys, "survey", "--rows", "8", "--cols", "8", "--trials", "0")
    (record,) = [
        s for s in results["sweep"] if s["side"] == 8 and s["object_cells"] == [0.5, 0.25]
    ]
    for planner in swept["planners"]:
        mine = record[planner["name"]]
        assert mine["expected_steps"] == planner["expected_detection_steps"]
        assert mine["expected_s"] == planner["expected_detection_s"]
    mission = cli_json(
        capsys, "mission", "--ed", "1.001", "--eb", "0.995", "--objects", "20", "--seed", "1"
    )
    mine = results["mission"]["E_d = 1.001, E_b = 0.995"]
    assert mine["objects"] == mission["objects"] and mine["drift"] == mission["drift"]


def _browser():
    for name in ("chromium", "chromium-browser", "google-chrome"):
        path = shutil.which(name)
        if path:
            return path
    return None


def test_report_renders_in_a_headless_browser(report_dir):
    browser = _browser()
    if browser is None:
        pytest.skip("no Chromium on this machine (.ci/run installs Debian's chromium package)")
    page = (report_dir / "index.html").resolve().as_uri()
    flags = [
        "--headless",
        "--no-sandbox",
        "--disable-gpu",
        "--disable-background-networking",
        "--disable-component-update",
        "--disable-sync",
        "--no-first-run",
        f"--user-data-dir={report_dir / '.chromium'}",
        "--virtual-time-budget=10000",
    ]
    dom = subprocess.run(
        [browser, *flags, "--dump-dom", page],
        capture_output=True,
        text=True,
        timeout=120,
        check=True,
    ).stdout
    body = re.search(r"<body([^>]*)>", dom)
    assert body, "the page did not render"
    attributes = dict(re.findall(r'data-(\w+)="([^"]*)"', body.group(1)))
    html = (report_dir / "index.html").read_text()
    assert int(attributes["figures"]) == html.count("<figure ")
    assert attributes["broken"] == "0"
    assert "errors" not in attributes
    shutil.rmtree(report_dir / ".chromium", ignore_errors=True)


def _mutated(results, change):
    import copy

    from robosurvey.report.claims import evaluate_claims

    r = copy.deepcopy(results)
    change(r)
    return {c.claim[:40]: c.verdict for c in evaluate_claims(r)}


def _set_planner(r, name, key, value):
    for p in r["surveying"]["8x8"]["planners"]:
        if p["name"] == name:
            p[key] = value(p) if callable(value) else value


def _worse_probabilistic(r):
    for s in r["sweep"]:
        s["probabilistic"]["expected_steps"] = s["lawnmower"]["expected_steps"] + 1


def _shrinking_advantage(r):
    for s in r["sweep"]:
        best = min(s["lawnmower"]["expected_steps"], s["floodfill"]["expected_steps"])
        s["probabilistic"]["expected_steps"] = best * (1 - 0.5 / s["side"])


def _pn_ramps(r):
    for p in r["surveying"]["8x8"]["planners"]:
        n = len(p["paper_pn"])
        p["paper_pn"] = [(k + 1) / n for k in range(n)]


def _strip_off(r):
    r["strip_widths_cells"][0]["both_unexplored"] *= 1.1


def _efficient(r):
    _set_planner(r, "probabilistic", "efficiency", 1.0)


def _slow_probabilistic(r):
    _set_planner(r, "probabilistic", "expected_detection_steps", 1e9)


CLAIM_FLIPS = [
    ("The probabilistic algorithm performs bet", _worse_probabilistic, "fails"),
    ("As the size of the area increases, the p", _shrinking_advantage, "fails"),
    (
        "The number of steps is the same in all t",
        lambda r: _set_planner(r, "probabilistic", "steps", 63),
        "holds",
    ),
    (
        "The number of steps is the same in all t",
        lambda r: [_set_planner(r, n, "steps", 70) for n in ("lawnmower", "floodfill")],
        "fails",
    ),
    ("P_n, the probability of finding the obje", _pn_ramps, "holds"),
    ("A strip with unexplored neighbours cover", _strip_off, "fails"),
    ("The probabilistic algorithm detects the ", _efficient, "holds"),
    ("The probabilistic algorithm detects the ", _slow_probabilistic, "fails"),
    (
        "A_max = 6 S D_w T / W degrees (eq. 4).",
        lambda r: r["robot"].update(a_max_paper_rad=r["robot"]["a_max_rad"]),
        "holds",
    ),
    (
        "An error in cm scale is observed with S ",
        lambda r: r["bound"]["sup_below_100rpm_1s"].update(emax_m=0.5, emax_mid_m=0.25),
        "fails",
    ),
    (
        "An error in cm scale is observed with S ",
        lambda r: r["bound"]["sup_below_100rpm_1s"].update(emax_m=0.05),
        "holds",
    ),
    (
        "The maximum error can be halved by takin",
        lambda r: r["bound"]["corrected"].update(emax_mid_m=r["bound"]["corrected"]["emax_m"]),
        "fails",
    ),
    (
        "Crowley's algorithm errs at turns while ",
        lambda r: [
            m.update(final_error_m=0.1) for m in r["square"]["methods"] if m["name"] == "midpoint"
        ],
        "holds",
    ),
    (
        "The accuracy of the algorithm is proport",
        lambda r: r["umbmark"]["one wheel, no noise"]["before"].update(
            emax_syst_m=r["umbmark"]["quantization_floor_m"] * 2
        ),
        "fails",
    ),
    (
        "The surveying algorithm coupled with the",
        lambda r: [m["reporting_error_m"].update(max=1.0) for m in r["mission"].values()],
        "fails",
    ),
    (
        "The surveying algorithm coupled with the",
        lambda r: [m["reporting_error_m"].update(max=0.01) for m in r["mission"].values()],
        "holds",
    ),
]


@pytest.mark.parametrize(("claim", "change", "expected"), CLAIM_FLIPS)
def test_every_verdict_follows_its_evidence(results, claim, change, expected):
    verdicts = _mutated(results, change)
    assert verdicts[claim] == expected


def test_every_claim_can_come_out_both_ways(results):
    from robosurvey.report.claims import CLAIMS

    flipped = {claim for claim, _, _ in CLAIM_FLIPS}
    assert len(flipped) == len(CLAIMS)
    seen = {c["claim"][:40]: c for c in results["claims"]}
    for claim in flipped:
        assert seen[claim]["rule"]  # the rule is stated beside the verdict
    for claim in flipped:  # evidence exists for each claim that gives another verdict
        outcomes = {expected for c, _, expected in CLAIM_FLIPS if c == claim}
        assert outcomes - {seen[claim]["verdict"]}, claim


def test_report_field_section_equals_the_survey_command(capsys, report_dir, results):
    from robosurvey.data import FIELDS_DIR

    html = (report_dir / "index.html").read_text()
    for name in ("field_l_pond_prior", "field_planners", "field_planners_far_prior"):
        assert f'<figure id="{name}">' in html
    section = results["field"]
    assert section["field"]["free_cells"] == 140 and section["field"]["prior"] == "map"
    survey = cli_json(
        capsys,
        "survey",
        "--area", str(FIELDS_DIR / "l-field.geojson"),
        "--obstacles", str(FIELDS_DIR / "l-field-pond.geojson"),
        "--prior", str(FIELDS_DIR / "l-field-prior.geojson"),
        "--cell", "5m", "--grid-angle", "auto", "--trials", "0",
    )  # fmt: skip
    expected = section["expected_steps"]["prior near the start's edge"]["from (0, 0)"]
    for planner in survey["planners"]:
        assert planner["expected_detection_steps"] == pytest.approx(
            expected[planner["name"]], rel=1e-12
        )
    assert section["montecarlo_agrees"] == (section["montecarlo_max_cdf_z"] <= 4.0)


def test_report_held_out_section_equals_calibrate_validate(capsys, report_dir, results):
    from robosurvey.report.held_out import QUICK_SETS

    mine = results["held_out"]
    assert mine["sets"] == list(QUICK_SETS)
    doc = cli_json(capsys, "calibrate", "validate", "--sets", *QUICK_SETS, "--coverage")
    for method, by_type in mine["median_ape_m"].items():
        for path_type, ape in by_type.items():
            assert ape == doc["median_m"][method][path_type]["ape"]
    assert mine["made_worse"]["fit-scrub"] == doc["made_worse"]["fit-scrub"]
    assert mine["real_coverage"]["all"] == doc["ellipse_coverage"]["all"]
    assert mine["ape_on_encoder_clock"] == doc["ellipse_coverage"]["ape_on_encoder_clock"]
    assert mine["ape_on_encoder_clock_by_method"] == doc["ape_on_encoder_clock"]
    assert mine["clock_rates"]["sets"] == doc["clock_rates"]["sets"]
    assert mine["clock_rates"]["rig"] == doc["clock_rates"]["rate_is_the_rigs"]
    # the best method, by the rule, makes no path type worse
    assert mine["made_worse"][mine["best"]] == []
    assert mine["target"]["free"]["met"] == (mine["target"]["free"]["median_ape_m"] <= 0.005)
    html = (report_dir / "index.html").read_text()
    assert 'id="held_out_validation"' in html and 'id="held_out_ellipses"' in html
