"""Identification (vbf.fit): recovery within the reported uncertainty, coverage over many
seeds, undeterminable parameters flagged, bad data, and `vbf fit`.

VBF_FIT_SEEDS=400 runs the coverage check over more seeds (default 40 each way)."""

from __future__ import annotations

import math
import os
import subprocess
import sys

import numpy as np
import pytest

import vbf
from vbf.cli import main
from vbf.fit import load_sweep, model_columns, save_sweep, synthesize_sweep

pytest.importorskip("scipy")

DEFAULT = vbf.Design.default()
TRUTH = {"drive.damping": 5e-5, "bowl.radius_of_gyration": 0.155}
TRUE = DEFAULT.replace(**TRUTH)
#: 30 points across the working mode (113.8 Hz for the true k, half-power band ~4 Hz).
SWEEP = np.linspace(95.0, 130.0, 30)
SEEDS = int(os.environ.get("VBF_FIT_SEEDS", "40"))


def test_recovers_the_parameters_from_noisy_data() -> None:
    data = synthesize_sweep(TRUE, SWEEP, noise=0.02, seed=7)
    r = vbf.fit(DEFAULT, data)
    assert r.parameters == ("drive.damping", "bowl.radius_of_gyration") and not r.undetermined
    assert r.start == {"drive.damping": DEFAULT["drive.damping"], "bowl.radius_of_gyration": DEFAULT["bowl.radius_of_gyration"]}
    for key, true in TRUTH.items():
        assert abs(r[key] - true) < 3 * r.standard_errors[key]
        assert r.design[key] == r.estimates[key]
        assert r.determined[key] and r.log_space[key]
        assert 0 < r.relative_errors[key] < 0.02
        assert math.isclose(r.relative_errors[key], r.standard_errors[key] / r[key], rel_tol=1e-12)
    assert r.weighted and r.dof == 3 * 30 - 2
    assert 0.6 < r.chi2 / r.dof < 1.5
    c = r.correlation
    assert np.allclose(np.diag(c), 1.0) and np.allclose(c, c.T) and abs(c[0, 1]) < 0.5
    # Noise-free data: recovered to the solver's precision.
    exact = vbf.fit(DEFAULT, synthesize_sweep(TRUE, SWEEP))
    for key, true in TRUTH.items():
        assert math.isclose(exact[key], true, rel_tol=1e-7)


@pytest.mark.parametrize("weighted", [True, False], ids=["stds", "no-stds"])
def test_coverage_over_many_seeds(weighted: bool) -> None:
    """About 95 % of the estimates lie within 2 reported standard errors of the truth."""
    within = {k: 0 for k in TRUTH}
    for seed in range(SEEDS):
        data = synthesize_sweep(TRUE, SWEEP, noise=0.02, seed=1000 * weighted + seed, stds=weighted)
        r = vbf.fit(DEFAULT, data)
        assert not r.undetermined and r.weighted is weighted
        for key, true in TRUTH.items():
            within[key] += abs(r[key] - true) < 2 * r.standard_errors[key]
    for key, n in within.items():
        assert 0.85 <= n / SEEDS <= 1.0, f"{key}: {n}/{SEEDS} within 2σ"


def test_data_far_below_the_mode_cannot_determine_the_damping() -> None:
    # Well below resonance the response is quasi-static: ν enters as (νω)² ~ 10⁻⁴.
    data = synthesize_sweep(TRUE, np.linspace(10, 40, 30), noise=0.02, seed=3)
    r = vbf.fit(DEFAULT, data)
    assert r.undetermined == ("drive.damping",) and not r.determined["drive.damping"]
    assert math.isnan(r["drive.damping"]) and math.isnan(r.standard_errors["drive.damping"])
    assert "relative standard error" in r.reasons["drive.damping"]
    assert r.design["drive.damping"] == DEFAULT["drive.damping"]  # held at the start
    # k still is determined (by the ω²N term), to a few %.
    assert abs(r["bowl.radius_of_gyration"] - 0.155) < 3 * r.standard_errors["bowl.radius_of_gyration"]
    assert np.isnan(r.correlation[0]).all() and r.correlation[1, 1] == 1.0
    text = r.report()
    assert "UNDETERMINED" in text and "! drive.damping: undetermined by these data" in text


def test_a_parameter_the_data_do_not_depend_on_is_flagged() -> None:
    data = synthesize_sweep(TRUE, SWEEP, noise=0.02, seed=4)
    r = vbf.fit(DEFAULT, data, ["drive.frequency_hz", "bowl.radius_of_gyration"])
    assert r.undetermined == ("drive.frequency_hz",)
    assert r.reasons["drive.frequency_hz"] == "the data do not depend on it"
    assert abs(r["bowl.radius_of_gyration"] - 0.155) < 3 * r.standard_errors["bowl.radius_of_gyration"]


def test_an_exact_degeneracy_is_flagged() -> None:
    """Scaling E, G, m and A together leaves every response unchanged (K ∝ (E, G),
    N ∝ m, W ∝ A): only combinations are determined, and the fit says so."""
    data = synthesize_sweep(TRUE.replace(**{"bowl.mass": 12.5}), SWEEP, noise=0.02, seed=2)
    keys = ["springs.leaf.youngs_modulus", "springs.leaf.shear_modulus", "bowl.mass", "drive.amplitude"]
    r = vbf.fit(TRUE, data, keys)
    assert set(r.undetermined) == {"springs.leaf.youngs_modulus", "springs.leaf.shear_modulus"}
    assert any("near-singular" in r.reasons[k] for k in r.undetermined)
    assert any("correlation +1.0" in r.reasons[k] for k in r.undetermined)
    # Held at the design's moduli, the mass and the force are determined again.
    assert abs(r["bowl.mass"] - 12.5) < 3 * r.standard_errors["bowl.mass"]
    assert abs(r["drive.amplitude"] - 200.0) < 3 * r.standard_errors["drive.amplitude"]


def test_three_parameters_and_linear_ones() -> None:
    """With the drive force unknown too: peak height ∝ A/ν, width ∝ ν — all determined."""
    true = TRUE.replace(**{"drive.amplitude": 180.0, "bowl.com_height": 0.04})
    data = synthesize_sweep(true, SWEEP, noise=0.01, seed=5, columns=("track_amplitude", "z_amplitude"))
    r = vbf.fit(DEFAULT, data, ["drive.damping", "bowl.radius_of_gyration", "drive.amplitude"])
    assert not r.undetermined
    for key, value in {**TRUTH, "drive.amplitude": 180.0}.items():
        assert abs(r[key] - value) < 4 * r.standard_errors[key]
    # bowl.com_height is signed (fitted linearly); with θz and z alone it is invisible.
    r2 = vbf.fit(DEFAULT, synthesize_sweep(TRUE, SWEEP, noise=0.01, seed=5), ["bowl.com_height"])
    assert not r2.log_space["bowl.com_height"] and r2.undetermined == ("bowl.com_height",)


# ---------------------------------------------------------------- data


def test_sweeps_from_csv_mappings_and_structured_arrays(tmp_path) -> None:
    data = synthesize_sweep(TRUE, SWEEP, noise=0.02, seed=1, columns=("theta_amplitude", "track_amplitude"))
    path = tmp_path / "sweep.csv"
    save_sweep(data, path)
    sweep = load_sweep(path)
    assert sweep.columns == ("theta_amplitude", "track_amplitude") and set(sweep.stds) == {"theta_amplitude", "track_amplitude"}
    for k, v in data.items():
        np.testing.assert_array_equal(sweep.to_dict()[k], v)  # full precision round trip
    structured = np.zeros(len(SWEEP), dtype=[(k, "f8") for k in data])
    for k, v in data.items():
        structured[k] = v
    results = [vbf.fit(DEFAULT, d) for d in (data, path, str(path), structured)]
    assert all(r.estimates == results[0].estimates for r in results)
    # Comments and blank lines are skipped.
    text = path.read_text().splitlines()
    (tmp_path / "commented.csv").write_text("# measured 2024\n\n" + "\n".join(text) + "\n")
    assert load_sweep(tmp_path / "commented.csv").size == 60


def test_synthesized_sweeps() -> None:
    clean = synthesize_sweep(TRUE, SWEEP)
    model = model_columns(TRUE, SWEEP)
    assert set(clean) == {"frequency_hz", "theta_amplitude", "z_amplitude", "phase_difference"}
    np.testing.assert_array_equal(clean["theta_amplitude"], model["theta_amplitude"])
    a = vbf.analyze(TRUE)
    single = model_columns(TRUE, [TRUE["drive.frequency_hz"]])
    assert math.isclose(single["track_amplitude"][0], a.track["semi_major"], rel_tol=1e-12)
    assert math.isclose(single["phase_difference"][0], a.response["phase_difference"], rel_tol=1e-9, abs_tol=1e-15)
    one, two = synthesize_sweep(TRUE, SWEEP, noise=0.05, seed=2), synthesize_sweep(TRUE, SWEEP, noise=0.05, seed=2)
    assert all(np.array_equal(one[k], two[k]) for k in one)
    np.testing.assert_allclose(one["z_amplitude_std"], 0.05 * model["z_amplitude"])
    assert "z_amplitude_std" not in synthesize_sweep(TRUE, SWEEP, noise=0.05, stds=False)


@pytest.mark.parametrize(
    ("content", "message"),
    [
        ("freq,theta_amplitude\n100,1e-4\n", r"no frequency_hz column \(columns: freq, theta_amplitude\)"),
        ("frequency_hz,theta_amplitude\n100,1e-4\n101,nan\n", "column theta_amplitude: non-finite value nan at line 3"),
        ("frequency_hz,theta_amplitude\n100,1e-4\n101,inf\n", "column theta_amplitude: non-finite value inf at line 3"),
        ("frequency_hz,theta_amplitude\n100,abc\n", "line 2: column theta_amplitude: 'abc' is not a number"),
        ("frequency_hz,theta_amp\n100,1e-4\n", "unknown column 'theta_amp'; expected frequency_hz and any of theta_amplitude"),
        ("frequency_hz\n100\n", "no measured column"),
        ("frequency_hz,theta_amplitude\n", "no data rows"),
        ("frequency_hz,theta_amplitude\n-5,1e-4\n", "column frequency_hz: -5.0 at line 2: must be > 0 Hz"),
        ("frequency_hz,z_amplitude,z_amplitude_std\n100,1e-4,0\n", "column z_amplitude_std: 0.0 at line 2: a standard deviation must be > 0"),
        ("frequency_hz,z_amplitude_std\n100,1e-4\n", "column z_amplitude_std without z_amplitude"),
        ("frequency_hz,z_amplitude\n100,-1e-4\n", "amplitudes must be > 0"),
        ("frequency_hz,z_amplitude\n100,1e-4,3\n", "line 2: 3 values for 2 columns"),
        ("", "empty: expected a header row"),
    ],
)
def test_bad_data_name_the_column(tmp_path, content: str, message: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(content)
    with pytest.raises(ValueError, match=message):
        vbf.fit(DEFAULT, path)


def test_bad_parameters_and_too_few_points() -> None:
    data = synthesize_sweep(TRUE, SWEEP[:1], columns=("z_amplitude",))
    with pytest.raises(ValueError, match=r"1 measured value \(1 frequency × 1 column\) for 2 parameters: need more than 2"):
        vbf.fit(DEFAULT, data)
    noisy = synthesize_sweep(TRUE, SWEEP[:1], noise=0.01, columns=("z_amplitude",))
    with pytest.raises(ValueError, match="for 2 parameters: need at least 2"):
        vbf.fit(DEFAULT, noisy)
    good = synthesize_sweep(TRUE, SWEEP, noise=0.01, seed=1)
    with pytest.raises(ValueError, match=r"^unknown key 'bowl.colour'; numeric keys: bowl.mass"):
        vbf.fit(DEFAULT, good, ["bowl.colour"])
    with pytest.raises(ValueError, match="springs.leaf.torsion is not numeric"):
        vbf.fit(DEFAULT, good, ["springs.leaf.torsion"])
    with pytest.raises(ValueError, match="springs.leaf.count is a whole number"):
        vbf.fit(DEFAULT, good, ["springs.leaf.count"])
    with pytest.raises(ValueError, match="an infinite pitch cannot be fitted"):
        vbf.fit(DEFAULT.replace(**{"drive.pitch": "inf"}), good, ["drive.pitch"])
    with pytest.raises(ValueError, match="drive.damping is given twice"):
        vbf.fit(DEFAULT, good, ["drive.damping", "drive.damping"])
    with pytest.raises(ValueError, match="no parameters"):
        vbf.fit(DEFAULT, good, [])


# ---------------------------------------------------------------- command line


def test_cli_fit_prints_writes_and_plots(tmp_path, capsys) -> None:
    design, data, png, out = tmp_path / "d.toml", tmp_path / "sweep.csv", tmp_path / "fit.png", tmp_path / "fitted.toml"
    design.write_text(DEFAULT.to_toml())
    save_sweep(synthesize_sweep(TRUE, SWEEP, noise=0.02, seed=11), data)
    assert main(["fit", str(design), str(data), "--param", "drive.damping", "--param", "bowl.radius_of_gyration", "--plot", str(png), "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "vbf fit: 30 frequencies (95 to 130 Hz)" in text and "correlation" in text and "χ² =" in text
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    fitted = vbf.Design.from_toml(out)
    assert abs(fitted["drive.damping"] - 5e-5) < 3e-6
    # Undetermined: flagged in the output, exit status 0 (the fit ran).
    save_sweep(synthesize_sweep(TRUE, np.linspace(10, 40, 30), noise=0.02, seed=3), data)
    assert main(["fit", str(design), str(data)]) == 0
    assert "! drive.damping: undetermined by these data" in capsys.readouterr().out


def test_cli_fit_param_takes_one_key_and_is_repeatable(tmp_path, capsys) -> None:
    # --param was nargs="+": `--param KEY DESIGN.toml DATA.csv` took both files for keys.
    design, data = tmp_path / "d.toml", tmp_path / "sweep.csv"
    design.write_text(DEFAULT.to_toml())
    save_sweep(synthesize_sweep(TRUE, SWEEP, noise=0.02, seed=11), data)
    assert main(["fit", "--param", "drive.damping", str(design), str(data)]) == 0
    text = capsys.readouterr().out
    assert "drive.damping" in text and "bowl.radius_of_gyration" not in text
    assert main(["fit", "--param", "drive.damping", "--param", "bowl.radius_of_gyration", str(design), str(data)]) == 0
    text = capsys.readouterr().out
    assert "drive.damping" in text and "bowl.radius_of_gyration" in text and "correlation" in text
    # Two keys after one --param: the second is not a key of --param (nor a third file).
    with pytest.raises(SystemExit) as e:
        main(["fit", str(design), str(data), "--param", "drive.damping", "bowl.radius_of_gyration"])
    assert e.value.code == 2 and "unrecognized arguments: bowl.radius_of_gyration" in capsys.readouterr().err


@pytest.mark.parametrize(
    ("content", "params", "message"),
    [
        ("freq,z_amplitude\n100,1e-5\n", [], "no frequency_hz column"),
        ("frequency_hz,z_amplitude\n100,nan\n", [], "column z_amplitude: non-finite value nan"),
        ("frequency_hz,z_amplitude\n100,1e-5\n", [], "1 measured value (1 frequency × 1 column) for 2 parameters"),
        ("frequency_hz,z_amplitude\n100,1e-5\n110,1e-5\n120,1e-5\n", ["--param", "springs.leaf.torsion"], "springs.leaf.torsion is not numeric"),
        ("frequency_hz,z_amplitude\n100,1e-5\n110,1e-5\n120,1e-5\n", ["--param", "bowl.colour"], "unknown key 'bowl.colour'; numeric keys:"),
    ],
)
def test_cli_bad_input_exits_2(tmp_path, content: str, params: list[str], message: str) -> None:
    design, data = tmp_path / "d.toml", tmp_path / "bad.csv"
    design.write_text(DEFAULT.to_toml())
    data.write_text(content)
    result = subprocess.run([sys.executable, "-m", "vbf", "fit", str(design), str(data), *params], capture_output=True, text=True)
    assert result.returncode == 2 and "Traceback" not in result.stderr
    assert result.stderr.startswith("vbf: error: ") and message in result.stderr and result.stderr.count("\n") == 1


def test_an_error_bar_its_profile_does_not_bear_out_is_undetermined() -> None:
    # 10–40 Hz, far below the mode: the linearised fit put ν at 2.2e-3 ± 3.5e-4 (and k at
    # 0.257 ± 0.028), 6σ from the truth along a valley of χ² that bends away; fixed 3σ
    # below its estimate, with k refitted, χ² rose by 2.3 instead of 9.
    data = synthesize_sweep(TRUE, np.linspace(10.0, 40.0, 30), noise=0.02, seed=15)
    r = vbf.fit(DEFAULT, data)
    assert r.undetermined == ("drive.damping",)
    assert "with the others refitted, χ² rises by 2.3, not 9: its error bar does not hold" in r.reasons["drive.damping"]
    k = r["bowl.radius_of_gyration"]
    assert abs(k - TRUTH["bowl.radius_of_gyration"]) < 2 * r.standard_errors["bowl.radius_of_gyration"]


def test_estimates_next_to_a_held_parameter_say_they_are_conditional_on_it() -> None:
    # Mass and radius of gyration enter (nearly) only as a combination: one is held, and
    # the other's error bar is the one given the held value, which was 110 σ off.
    truth = vbf.Design.default().replace(**{"bowl.mass": 12.5, "bowl.radius_of_gyration": 0.155})
    data = vbf.synthesize_sweep(truth, np.linspace(95, 130, 30), noise=0.02, seed=1)
    r = vbf.fit(vbf.Design.default(), data, ["bowl.mass", "bowl.radius_of_gyration"])
    assert r.undetermined == ("bowl.mass",)
    assert any("conditional on bowl.mass = 12 (held)" in note for note in r.notes)
    assert "note: the estimates of bowl.radius_of_gyration are conditional on bowl.mass = 12 (held)" in r.report()


def test_columns_of_different_noise_without_stds_are_flagged() -> None:
    # One noise scale for every column: 2 % on amplitudes and 2e-6 rad on phases had
    # covered the truth within 2σ in 83.5 % of fits.
    truth = vbf.Design.default().replace(**{"drive.damping": 9e-5})
    data = vbf.synthesize_sweep(truth, np.linspace(95, 130, 30), noise=0.02, phase_noise=2e-6, seed=2,
                                columns=["theta_amplitude", "phase_difference"], stds=False)
    r = vbf.fit(vbf.Design.default(), data, ["drive.damping"])
    assert any("the columns' residuals differ in scale" in note for note in r.notes)
    same = vbf.synthesize_sweep(truth, np.linspace(95, 130, 30), noise=0.02, seed=2, columns=["theta_amplitude", "phase_difference"], stds=False)
    assert not any("differ in scale" in note for note in vbf.fit(vbf.Design.default(), same, ["drive.damping"]).notes)


def test_a_csv_not_in_utf8_is_named(tmp_path) -> None:
    path = tmp_path / "sweep.csv"
    path.write_text("frequency_hz,theta_amplitude\n100,1e-3\n", encoding="utf-16")
    with pytest.raises(ValueError, match=rf"{path.name}: not a text file in UTF-8"):
        vbf.fit(vbf.Design.default(), path)


def test_nothing_fitted_is_said_so() -> None:
    data = vbf.synthesize_sweep(vbf.Design.default(), np.linspace(95, 130, 30), noise=0.01, seed=4)
    r = vbf.fit(vbf.Design.default(), data, ["drive.frequency_hz"])
    assert r.undetermined == ("drive.frequency_hz",)
    assert "nothing fitted: every parameter is undetermined by these data" in r.report() and "nan" not in r.report().split("\n")[-1]


def test_the_notes_stay_quiet_where_nothing_is_wrong() -> None:
    truth = vbf.Design.default().replace(**{"drive.damping": 9e-5})
    exact = vbf.synthesize_sweep(truth, np.linspace(95, 130, 30))  # no noise: residuals are round-off
    assert not vbf.fit(vbf.Design.default(), exact, ["drive.damping"]).notes
    # A held key the data do not depend on leaves the others as they are.
    data = vbf.synthesize_sweep(truth, np.linspace(95, 130, 30), noise=0.01, seed=5)
    r = vbf.fit(vbf.Design.default(), data, ["drive.damping", "bowl.track_angle_deg"])
    assert r.undetermined == ("bowl.track_angle_deg",) and not any("conditional" in note for note in r.notes)


def test_a_bad_byte_after_a_byte_order_mark_is_located(tmp_path) -> None:
    path = tmp_path / "bom.csv"
    text = b"\xef\xbb\xbffrequency_hz,theta_amplitude\n100,1e-3\xff\n"
    path.write_bytes(text)
    at = text.index(b"\xff")
    with pytest.raises(ValueError, match=f"byte {at}:"):
        vbf.fit(vbf.Design.default(), path)


@pytest.mark.parametrize(("sep", "by", "decimals"), [(";", "semicolons", " (and the decimals with points, not commas)"), ("\t", "tabs", "")])
def test_a_csv_not_separated_by_commas_says_so(tmp_path, sep: str, by: str, decimals: str) -> None:
    # A spreadsheet's export with semicolons (a locale with decimal commas) or tabs had read
    # as one column "frequency_hz;theta_amplitude" whose values were "not a number".
    path = tmp_path / "sweep.csv"
    header = sep.join(["frequency_hz", "theta_amplitude"])
    path.write_text(f"# exported\n{header}\n95.0{sep}0.00038\n100.0{sep}0.00050\n")
    with pytest.raises(ValueError) as info:
        load_sweep(path)
    assert str(info.value) == (f"{path}, line 2: the header {header!r} has no commas: its columns are separated by {by}; "
                               f"separate them by commas{decimals}")
    # A header with commas is the CSV's own, whatever its cells hold.
    path.write_text("frequency_hz,theta_amplitude\n95.0,0.00038\n100.0,0.00050\n")
    assert load_sweep(path).size == 2


# ---------------------------------------------------------------- fuzzing review fixes


def test_tiny_stds_refused_naming_the_std_column(tmp_path, capsys):
    import warnings

    data = tmp_path / "tiny.csv"
    data.write_text("frequency_hz,z_amplitude,z_amplitude_std\n100,1e-5,1e-300\n105,1.2e-5,1e-300\n110,2e-5,1e-300\n")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no numpy overflow warnings leak
        with pytest.raises(ValueError, match=r"z_amplitude_std: standard deviations so small the weighted residuals overflow"):
            vbf.fit(DEFAULT, data, ["drive.damping"])
        assert main(["fit", str(_PUZZLES), str(data), "--param", "drive.damping"]) == 2
    err = capsys.readouterr().err
    assert "z_amplitude_std: standard deviations so small" in err and "infs or NaNs" not in err


_PUZZLES = __import__("pathlib").Path(__file__).resolve().parent.parent / "examples" / "designs" / "puzzles.toml"


def test_residual_overflow_inside_the_fit_is_named():
    from vbf.fit._fit import _overflow, _parameter, _residual_function

    sweep = load_sweep({"frequency_hz": [100.0, 110.0], "z_amplitude": [1e-5, 2e-5], "z_amplitude_std": [1e-80, 1e-80]})
    sweep.values["z_amplitude"][:] = 1e250  # past the up-front check: the residuals overflow
    fun = _residual_function(DEFAULT, sweep, [_parameter(DEFAULT, "drive.damping")])
    with pytest.raises(ValueError, match=r"z_amplitude_std: standard deviations so small"):
        fun(np.array([_parameter(DEFAULT, "drive.damping").variable(float(DEFAULT["drive.damping"]))]))
    assert isinstance(_overflow(sweep, "z_amplitude"), ValueError)


@pytest.mark.parametrize(
    "kw, exc, pattern",
    [
        ({"noise": "x"}, TypeError, r"noise = 'x': must be a finite number"),
        ({"noise": float("nan")}, ValueError, r"noise = nan"),
        ({"noise": True}, TypeError, r"noise = True"),
        ({"phase_noise": "x"}, TypeError, r"phase_noise = 'x'"),
        ({"seed": -1}, ValueError, r"seed = -1: must be a non-negative integer"),
        ({"seed": 1.5}, TypeError, r"seed = 1.5: must be a non-negative integer"),
    ],
)
def test_synthesize_sweep_bad_arguments_named(kw, exc, pattern):
    with pytest.raises(exc, match=pattern):
        synthesize_sweep(DEFAULT, [100.0], **kw)


@pytest.mark.parametrize("f, exc", [("x", TypeError), (None, TypeError), ([True], TypeError), ([0.0], ValueError), ([float("nan")], ValueError)])
def test_synthesize_sweep_bad_frequencies_named(f, exc):
    with pytest.raises(exc, match=r"frequency_hz = "):
        synthesize_sweep(DEFAULT, f)


@pytest.mark.parametrize(
    "kw, exc, pattern",
    [
        ({"relative_error_limit": "x"}, TypeError, r"relative_error_limit = 'x': must be a finite number > 0"),
        ({"relative_error_limit": float("nan")}, ValueError, r"relative_error_limit = nan"),
        ({"relative_error_limit": 0}, ValueError, r"relative_error_limit = 0"),
        ({"max_correlation": float("nan")}, ValueError, r"max_correlation = nan: must be a finite number in \(0, 1\]"),
        ({"max_correlation": None}, TypeError, r"max_correlation = None"),
    ],
)
def test_fit_bad_limits_named(kw, exc, pattern):
    data = synthesize_sweep(TRUE, SWEEP[:5], noise=0.01, seed=1)
    with pytest.raises(exc, match=pattern):
        vbf.fit(DEFAULT, data, ["drive.damping"], **kw)
