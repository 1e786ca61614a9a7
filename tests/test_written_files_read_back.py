"""Every gripper file the tool writes is one its commands read back: one rule of "has a tendon path"
(the model's ``evaluate(...).valid`` at ``design_q``) for the writer, the reader and the model."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import tendon_model as tm
from tendon_model.cli.app import main
from tendon_model.explorer.state import design_toml
from tendon_model.model.evaluation import tendon_path_problems
from tendon_model.specs.grippers import GripperError, read_gripper, write_gripper

RADII = tm.paper_gripper("paper-radii")
PAPER = tm.paper_gripper()


def _has_path(g, design) -> bool:
    return bool(tm.evaluate(g, design, g.design_q).valid)


def _round_trip(g, design, path) -> bool:
    """Write ``g`` with ``design`` and read it back: True if written (and read back to the same
    design); False if refused, in which case no file is left."""
    try:
        write_gripper(g.with_design(design), path)
    except GripperError as exc:
        assert "no tendon path" in str(exc) and str(path) in str(exc)
        assert not path.exists()
        return False
    back = read_gripper(path)  # raises if the file cannot be read: the property under test
    np.testing.assert_array_equal(back.initial_design, np.asarray(design, dtype=float))
    path.unlink()
    return True


def rp2_on_rp1():
    """The paper's initial design with RP2 moved onto RP1 (frame B): the taut tendon leaves RP2."""
    design = PAPER.initial_design.copy()
    names = list(PAPER.variable_names)
    design[[names.index("x_RP2"), names.index("y_RP2")]] = design[[names.index("x_RP1"), names.index("y_RP1")]]
    return design


def test_a_design_the_model_evaluates_is_a_file_the_reader_reads(tmp_path):
    design = rp2_on_rp1()
    r = tm.evaluate(PAPER, design, PAPER.design_q)
    assert bool(r.valid) and not bool(r.touched[list(PAPER.route.names).index("RP2")])
    assert tendon_path_problems(PAPER, design) == []  # the reader's rule is the model's
    path = write_gripper(PAPER.with_design(design), tmp_path / "rp2-on-rp1.toml")
    back = read_gripper(path)
    assert float(tm.evaluate(back, back.initial_design, back.design_q).fte) == pytest.approx(float(r.fte), abs=1e-12)
    # under the paper's convention (every element wrapped) the same design has no path: refused there
    paper_wrapping = PAPER.replace(wrapping="paper")
    assert not _has_path(paper_wrapping, design)
    with pytest.raises(GripperError, match="'RP1' to .* 'RP2': their centres coincide"):
        write_gripper(paper_wrapping.with_design(design), tmp_path / "refused.toml")
    assert not (tmp_path / "refused.toml").exists()


def test_paper_radii_designs_without_a_path_are_never_written(tmp_path):
    rng = np.random.default_rng(20261222)
    designs = rng.uniform(RADII.lower, RADII.upper, size=(300, RADII.n_variables))
    valid = tm.evaluate(RADII, designs, RADII.design_q).valid
    assert 0 < (~valid).sum() < len(designs)  # the bounds hold both kinds (about 2 % without a path)
    written = [_round_trip(RADII, d, tmp_path / "g.toml") for d in designs]
    np.testing.assert_array_equal(written, valid)


def test_designs_at_the_edge_of_the_rule(tmp_path):
    """Bisect between a design with a path and one without, down to 1e-9 mm: on both sides of the
    edge, what is written is read back and what has no path is refused."""
    rng = np.random.default_rng(7)
    designs = rng.uniform(RADII.lower, RADII.upper, size=(300, RADII.n_variables))
    valid = tm.evaluate(RADII, designs, RADII.design_q).valid
    pairs = [
        (designs[i], designs[j]) for i, j in zip(np.flatnonzero(valid)[:3], np.flatnonzero(~valid)[:3], strict=True)
    ]
    assert len(pairs) == 3
    for good, bad in pairs:
        lo, hi = 0.0, 1.0
        while (hi - lo) * np.abs(bad - good).max() > 1e-9:
            mid = 0.5 * (lo + hi)
            lo, hi = (mid, hi) if _has_path(RADII, good + mid * (bad - good)) else (lo, mid)
        for t in (lo, hi):
            d = good + t * (bad - good)
            assert _round_trip(RADII, d, tmp_path / "edge.toml") == _has_path(RADII, d)
        assert _has_path(RADII, good + lo * (bad - good)) and not _has_path(RADII, good + hi * (bad - good))


@settings(max_examples=60, deadline=None)
@given(st.lists(st.floats(0.0, 1.0), min_size=RADII.n_variables, max_size=RADII.n_variables))
def test_whatever_write_gripper_accepts_read_gripper_reads(tmp_path_factory, shares):
    lower, upper = np.asarray(RADII.lower), np.asarray(RADII.upper)
    design = lower + np.asarray(shares) * (upper - lower)
    path = tmp_path_factory.mktemp("h") / "g.toml"
    assert _round_trip(RADII, design, path) == _has_path(RADII, design)


def _no_path_design():
    design = PAPER.initial_design.copy()
    design[2:4] = [0.0, 1.0]  # RP1 inside P1 (frame B)
    assert not _has_path(PAPER, design)
    return design


def test_export_toml_and_the_explorer_refuse_a_design_with_no_path(tmp_path, capsys):
    design = _no_path_design()
    target = tmp_path / "x.toml"
    argv = ["export", "--gripper", "paper", "--design", *(repr(float(v)) for v in design), "--format", "toml"]
    assert main([*argv, "--output", str(target)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "design 'design'" in err and "no tendon path" in err and "Traceback" not in err
    assert not target.exists()
    with pytest.raises(GripperError, match="TOML download: not written: .* no tendon path"):
        design_toml(PAPER, design)
    assert read_gripper_from_text(tmp_path, design_toml(PAPER, rp2_on_rp1())) is not None


def read_gripper_from_text(folder, text):
    path = folder / "download.toml"
    path.write_text(text)
    return read_gripper(path)
