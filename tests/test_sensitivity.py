"""The Sobol pipeline (tendon_model.analysis.sobol.sobol_analysis) and ``tendon sensitivity``.

Ishigami function (Ishigami & Homma 1990), a = 7, b = 0.1, X_i ~ U(-pi, pi): analytic indices
S1 = (0.3139, 0.4424, 0), ST = (0.5576, 0.4424, 0.2437) (Saltelli et al. 2008, "Global
Sensitivity Analysis: The Primer"; the closed forms of the Ishigami variances).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
import pytest

from tendon_model.analysis.sobol import sobol_analysis
from tendon_model.analysis.uncertainty import UncertainParameter, UncertaintySpec
from tendon_model.cli.app import main

S1_ISHIGAMI = np.array([0.3139, 0.4424, 0.0])
ST_ISHIGAMI = np.array([0.5576, 0.4424, 0.2437])


def ishigami(x, a=7.0, b=0.1):
    return np.sin(x[:, 0]) + a * np.sin(x[:, 1]) ** 2 + b * x[:, 2] ** 4 * np.sin(x[:, 0])


def test_ishigami_indices_match_the_published_ones():
    spec = UncertaintySpec([UncertainParameter(f"x.{i}", "uniform", -np.pi, np.pi) for i in range(3)])

    def model(x):  # two "designs": the function and 2x it (same indices), one call
        y = ishigami(x)
        return {"y": np.stack([y, 2 * y])}

    r = sobol_analysis(spec, model, n_base=2**13, seed=7)
    assert r.S1["y"].shape == (2, 3)
    for d in range(2):
        # Tolerance from the sample size: SALib's bootstrap half-width of the 95 % interval
        # (1.96 standard errors at N = 8192); 2x it is ~4 standard errors. The interval itself
        # must be narrow enough (0.05) for the check to mean something.
        for got, conf, ref in ((r.S1, r.S1_conf, S1_ISHIGAMI), (r.ST, r.ST_conf, ST_ISHIGAMI)):
            assert np.all(conf["y"][d] < 0.05)
            assert np.all(np.abs(got["y"][d] - ref) <= 2 * conf["y"][d] + 1e-3)
    # seeded: the same numbers again
    again = sobol_analysis(spec, model, n_base=2**13, seed=7)
    np.testing.assert_array_equal(again.ST["y"], r.ST["y"])


ANALYSIS = """
gripper = "paper"
designs = ["initial", "paper-optimum"]
n_base = 64
seed = 1
[[design]]
name = "mine"
values = [-11.0, -10.0, 4.1519, 10.3772, 6.4615, 27.7812, -4.5391, 9.6753]
[[parameter]]
name = "pin mu"
path = ["RP0.mu", "RP1.mu", "RP2.mu", "RP3.mu"]
kind = "uniform"
low = 0.15
high = 0.25
[[parameter]]
path = "P1.mu_bushing"
kind = "normal"
mean = 0.08
sd = 0.005
[[parameter]]
path = "RP1.y"
kind = "uniform"
low = -0.1
high = 0.1
offset = true
"""


def test_the_command_writes_indices_and_a_figure(tmp_path):
    file = tmp_path / "small.toml"
    file.write_text(ANALYSIS)
    assert main(["sensitivity", str(file), "--results", str(tmp_path / "res")]) == 0
    frame = pd.read_parquet(tmp_path / "res" / "sensitivity" / "small.parquet")
    assert len(frame) == 3 * 3 * 3  # designs x outputs x parameters
    assert set(frame["parameter"]) == {"pin mu", "P1.mu_bushing", "RP1.y"}
    assert frame[["S1", "S1_conf", "ST", "ST_conf"]].notna().all().all()
    # the attachment's mu enters no factor (docs/model.md); the pins' shared mu dominates the initial FTE
    initial = frame[(frame.design == "initial") & (frame.output == "fte")].set_index("parameter")
    assert initial.loc["pin mu", "ST"] > 0.5
    assert (tmp_path / "res" / "figures" / "small.png").is_file()


@pytest.mark.parametrize(
    "change, message",
    [
        (('kind = "normal"', 'kind = "gamma"'), "small.toml: parameter[1] ('P1.mu_bushing') `kind` must be one of"),
        (("low = 0.15", "low = 0.3"), "small.toml: parameter[0] ('pin mu') needs low < high"),
        (("sd = 0.005", "sd = -0.005"), "small.toml: parameter[1] ('P1.mu_bushing') `sd` must be >= 0"),
        (('path = "RP1.y"', 'path = "RP7.y"'), "small.toml: parameter[2].path uncertain parameter 'RP7.y'"),
        (("n_base = 64", "n_base = 100"), "small.toml: n_base must be a power of two"),
        (("seed = 1", "seed = -1"), "small.toml: seed must be an integer"),
    ],
)
def test_bad_input_is_one_line_naming_file_and_key(tmp_path, capsys, change, message):
    file = tmp_path / "small.toml"
    file.write_text(ANALYSIS.replace(*change))
    assert main(["sensitivity", str(file), "--results", str(tmp_path / "res")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert message in err, err
    assert not (tmp_path / "res" / "sensitivity").exists()


def test_the_memory_estimate_bounds_what_an_analysis_takes(tmp_path):
    """The resident set of an analysis grows by less than sobol_memory_bytes says
    (measured in a fresh process; ru_maxrss is the peak), and the model runs in chunks, so the
    growth is far below the unchunked model's (about 300 bytes per design and sample before)."""
    import subprocess
    import sys

    script = f"""
import resource, tomllib
from pathlib import Path
from tendon_model import stroke_metrics
from tendon_model.analysis.sobol import sobol_memory_bytes
from tendon_model.specs.analysis import parse_analysis
from tendon_model.studies.sensitivity import run_analysis
data = tomllib.loads({ANALYSIS!r}); data["n_base"] = 16384
a = parse_analysis(data, Path("small.toml"))
stroke_metrics(a.gripper, a.gripper.initial_design[None], 5)  # imports and compiled kernels first
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
run_analysis(a, n_grid=11)
grown = (resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before) * 1024
print(grown, sobol_memory_bytes(len(a.spec), 16384, len(a.designs), len(a.outputs)))
"""
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, check=True, cwd=tmp_path)
    grown, estimate = map(int, out.stdout.split())
    assert 0 <= grown <= estimate


def test_an_analysis_too_large_for_memory_is_refused_when_read(tmp_path, capsys):
    """The shipped analysis at n_base = 2^20 (8 parameters, 3 designs) ended in a
    MemoryError after 37 s; it is refused from its size when the file is read, naming the file
    and the key, and nothing is written."""
    from pathlib import Path

    shipped = (Path(__file__).parents[1] / "analyses" / "sensitivity.toml").read_text(encoding="utf-8")
    file = tmp_path / "big.toml"
    file.write_text(shipped.replace("n_base = 4096", "n_base = 1048576"))
    assert main(["sensitivity", str(file), "--results", str(tmp_path / "res")]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "Traceback" not in err
    assert "big.toml: n_base: 1048576 with 8 parameters, 3 designs and 3 outputs needs about" in err, err
    assert "SOBOL_MEMORY_BUDGET_BYTES" in err
    assert not (tmp_path / "res").exists()


def test_the_report_never_embeds_a_figure_of_other_data(tmp_path):
    """A rerun with --no-figure after the analysis changed (one parameter fewer) leaves the old
    figure on disk; the report must not show it as the figure of the new numbers."""
    file = tmp_path / "small.toml"
    file.write_text(ANALYSIS)
    res = tmp_path / "res"
    assert main(["sensitivity", str(file), "--results", str(res)]) == 0
    assert main(["report", "--results", str(res)]) == 0
    assert "](figures/small.png)" in (res / "report.md").read_text()  # drawn from these data: shown

    last = ANALYSIS.rindex("[[parameter]]")
    file.write_text(ANALYSIS[:last])  # without RP1.y
    assert main(["sensitivity", str(file), "--results", str(res), "--no-figure"]) == 0
    assert (res / "figures" / "small.png").is_file()  # the old figure is still there
    assert main(["report", "--results", str(res)]) == 0
    report = (res / "report.md").read_text()
    assert "figures/small.png" not in report
    assert "Figure not drawn from the current data (`sensitivity/small.parquet` changed since)" in report
    assert "without `--no-figure`" in report

    assert main(["sensitivity", str(file), "--results", str(res)]) == 0  # redrawn: shown again
    assert main(["report", "--results", str(res)]) == 0
    assert "](figures/small.png)" in (res / "report.md").read_text()


def test_a_figure_without_a_record_of_its_data_is_left_out(tmp_path):
    """A figure drawn but never recorded (killed before its record was written, or drawn by an
    older version) counts as stale."""
    file = tmp_path / "small.toml"
    file.write_text(ANALYSIS)
    res = tmp_path / "res"
    assert main(["sensitivity", str(file), "--results", str(res)]) == 0
    (res / "figures" / "small.sources.json").unlink()
    assert main(["report", "--results", str(res)]) == 0
    report = (res / "report.md").read_text()
    assert "figures/small.png" not in report and "no record of the data it was drawn from" in report
