"""The strain signal chain against hand-derived bridge equations (bench-models.md, "Strain-gauge
bridge in bending"), the robot-file section, and K_s in the signal's unit.

Hand derivation (Wheatstone bridge, gauges on opposite faces in bending, eps on the tension face):
quarter bridge, one active arm R(1 + GF eps): V_out/V_ex = (1 + GF eps)/(2 + GF eps) - 1/2
= GF eps / (4 + 2 GF eps) ~ GF eps / 4; half bridge, two arms +eps/-eps adjacent:
V_out/V_ex = (1 + GF eps)/2 - 1/2 = GF eps/2 (exact); full bridge: GF eps (exact).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from fltune.errors import InputError
from fltune.strain_signal import StrainSignal, signal_from_mapping

ROOT = Path(__file__).resolve().parents[1]


def _wheatstone(bridge: str, gf: float, eps: float) -> float:
    """Bridge output per excitation volt from the resistor network itself (R = 1)."""
    up, dn = 1.0 + gf * eps, 1.0 - gf * eps
    if bridge == "quarter":      # arms: R_active, R | R, R
        return up / (up + 1.0) - 0.5
    if bridge == "half":         # R_up, R_down adjacent | R, R
        return up / (up + dn) - 0.5
    return up / (up + dn) - dn / (up + dn)   # full: both halves active


@pytest.mark.parametrize("bridge", ["quarter", "half", "full"])
def test_volts_per_strain_matches_the_wheatstone_network(bridge):
    eps = 1e-6   # 1 microstrain: the quarter bridge's nonlinearity GF eps/2 is 1e-6 relative
    sig = StrainSignal(unit="V", bridge=bridge, gauge_factor=2.1, excitation_v=5.0, amplifier_gain=200.0)
    hand = 200.0 * 5.0 * _wheatstone(bridge, 2.1, eps) / eps
    assert sig.signal_per_strain == pytest.approx(hand, rel=5e-6)


def test_units_scale_as_derived():
    base = dict(bridge="half", gauge_factor=2.0, excitation_v=10.0, amplifier_gain=100.0)
    v = StrainSignal(unit="V", **base).signal_per_strain
    assert v == pytest.approx(100.0 * 10.0 * 2.0 / 2.0)       # G V_ex GF/2 = 1000 V per m/m
    assert StrainSignal(unit="mV", **base).signal_per_strain == pytest.approx(1e3 * v)
    c = StrainSignal(unit="counts", adc_bits=16, adc_range_v=10.0, **base).signal_per_strain
    assert c == pytest.approx(v * 65536 / 10.0)               # one count = 10/65536 V
    assert StrainSignal(unit="microstrain").signal_per_strain == 1e6
    assert StrainSignal().signal_per_strain == 1.0


def test_offset_and_sign_round_trip_and_adc_code():
    sig = StrainSignal(unit="counts", bridge="full", gauge_factor=2.0, excitation_v=5.0,
                       amplifier_gain=100.0, adc_bits=12, adc_range_v=10.0, offset=2048.0, sign=-1)
    eps = 3.0e-4
    raw = sig.to_signal(eps)
    # ADC code of V_out = -(G V_ex GF eps) on a bipolar +-5 V converter: (V_out + 5) / (10/4096)
    v_out = -100.0 * 5.0 * 2.0 * eps
    assert raw == pytest.approx((v_out + 5.0) / (10.0 / 4096), rel=1e-12)
    assert sig.to_strain(raw) == pytest.approx(eps, rel=1e-12)


def _fail(field, msg):
    return InputError(msg, field=field)


@pytest.mark.parametrize("d, field", [
    ({"unit": "volts"}, "unit"), ({"unit": "V"}, "excitation_v"),
    ({"unit": "counts", "excitation_v": 5.0}, "adc_bits"), ({"sign": 2}, "sign"),
    ({"bridge": "double"}, "bridge"), ({"gauge_factor": -2.0}, "gauge_factor"),
    ({"offset": math.nan}, "offset"), ({"adc_bits": 40}, "adc_bits"), ({"typo": 1}, "typo")])
def test_bad_signal_fields_name_the_field(d, field):
    with pytest.raises(InputError) as e:
        signal_from_mapping(d, _fail)
    assert e.value.field == f"strain_gauge.signal.{field}"


def test_robot_file_signal_section_legacy_aliases_and_both_given(tmp_path):
    from fltune.cli.main import main as cli
    from click.testing import CliRunner
    from fltune.fileio import read_yaml, dump_yaml
    from fltune.robot import load_robot

    d = read_yaml(ROOT / "recipes" / "paper-al-beam.yaml")
    legacy = load_robot(ROOT / "recipes" / "paper-al-beam.yaml")
    assert legacy.strain_gauge.signal is None            # aliases: unit strain, half bridge
    d["strain_gauge"]["signal"] = {"unit": "mV", "bridge": "half", "excitation_v": 5.0}
    p = tmp_path / "both.yaml"
    p.write_text(dump_yaml(d))
    res = CliRunner().invoke(cli, ["design", str(p)])
    assert res.exit_code == 2
    assert "strain_gauge.gauge_factor" in res.output and "signal" in res.output
    assert res.output.count("\n") <= 2


def test_strain_gain_unit_converts_to_m_per_m():
    import dataclasses
    from fltune.robot import load_robot
    from fltune.strain_signal import strain_gain_in_m_per_m

    r = load_robot(ROOT / "recipes" / "carbon-tube-heavy.yaml")
    sig = r.strain_gauge.signal
    assert sig.unit == "counts"
    k_counts = 1150.0 / sig.signal_per_strain
    r2 = dataclasses.replace(r, controller=dataclasses.replace(r.controller, strain_gain=k_counts,
                                                               strain_gain_unit="counts"))
    assert strain_gain_in_m_per_m(r2) == pytest.approx(1150.0, rel=1e-12)
    r3 = dataclasses.replace(r, controller=dataclasses.replace(r.controller, strain_gain=1150e-6,
                                                               strain_gain_unit="microstrain"))
    assert strain_gain_in_m_per_m(r3) == pytest.approx(1150.0, rel=1e-12)
