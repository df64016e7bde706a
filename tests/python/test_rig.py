"""How a rig's own Python tests use emu-brake: run a scenario that carries its expectations,
then read the verdicts from the JUnit report, as a CI server would."""

import pathlib
import xml.etree.ElementTree as ET

ROOT = pathlib.Path(__file__).resolve().parents[2]


def verdicts(junit):
    suite = ET.parse(junit).getroot().find("testsuite")
    return {c.get("name"): c.find("failure") for c in suite.iter("testcase")}


def run_scenario(emu_brake, scenario, junit):
    return emu_brake(
        "run", "--preset", "paper-tm-mmt", "--v0", "120",
        "--scenario", scenario, "--junit", junit, check=False,
    )


def test_a_tcu_lost_mid_stop_meets_every_expectation(emu_brake, tmp_path):
    junit = tmp_path / "tcu-lost.xml"
    p = run_scenario(emu_brake, ROOT / "scripts/scenario-tcu-lost.toml", junit)
    assert p.returncode == 0, p.stdout
    v = verdicts(junit)
    assert len(v) == 6
    assert all(f is None for f in v.values()), v
    assert "car 3 air force takes over" in v


def test_a_wrong_expectation_is_a_failure_in_the_report(emu_brake, tmp_path):
    text = (ROOT / "scripts/scenario-driver-silent.toml").read_text()
    wrong = text.replace("within_ms = 100", "within_ms = 10")
    assert wrong != text
    scenario = tmp_path / "wrong.toml"
    scenario.write_text(wrong)
    junit = tmp_path / "wrong.xml"
    p = run_scenario(emu_brake, scenario, junit)
    assert p.returncode == 1
    v = verdicts(junit)
    failed = {name: f for name, f in v.items() if f is not None}
    assert list(failed) == ["EB latched when the desk falls silent"], failed
    assert "ms after the last DriverCommand" in failed["EB latched when the desk falls silent"].get("message")
