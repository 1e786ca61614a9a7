"""Text from files and folder names is data: escaped where it reaches HTML or Markdown, never a path.

A gripper's ``name``, a study folder's name and the names a results folder stores can be anything
someone else wrote; the helpers of :mod:`tendon_model.io` escape them, and the commands that write
files name them with :func:`tendon_model.io.file_name`. The browser side (the explorer's panes, its
sliders) is in ``tests/test_explorer_browser.py``.
"""

from __future__ import annotations

import re
import zipfile
from pathlib import Path

import pytest

import tendon_model as tm
from tendon_model.cli.app import main
from tendon_model.errors import StudyError
from tendon_model.io import file_name, html_text, inside, markdown_code, markdown_text
from tendon_model.specs.grippers import write_gripper
from tendon_model.specs.study import parse_study

SCRIPT = "<img src=x onerror=alert(2)>"
"""A name that runs JavaScript where it is written into HTML unescaped (and into Markdown, which passes HTML)."""

PATH_NAMES = ["../x", "/tmp/tendon-absolute-name", "a/b", "..", "a\\b/../../c"]
"""Gripper names that, joined to a folder, would leave it or make a sub-folder."""


def _tag_free(text: str) -> bool:
    """No HTML tag can start anywhere in ``text``."""
    return re.search(r"<[A-Za-z/!?]", text) is None


@pytest.mark.parametrize("text", [SCRIPT, "</p><script>alert(1)</script>", "a\n# heading\n| x |", "`b`<i>"])
def test_escaped_text_holds_no_markup(text):
    assert _tag_free(html_text(text)) and "\n" not in html_text(text)
    md = markdown_text(text)
    assert _tag_free(md) and "\n" not in md
    assert "#" not in md.replace("\\#", "") and "|" not in md.replace("\\|", "")
    code = markdown_code(text)
    fence = re.match(r"`+", code).group()
    # the text sits inside one code span: no run of backticks as long as the fence inside it
    assert code.endswith(fence) and fence not in code[len(fence) : -len(fence)]


def test_ordinary_names_read_unchanged():
    for name in ("paper", "three-phalanx", "x_RP0", "fte_min_stroke", "contact_margin_stroke >= 0"):
        assert markdown_text(name) == name
        assert html_text(name).replace("&gt;", ">") == name


@pytest.mark.parametrize("name", PATH_NAMES + [SCRIPT, "", "...", "--x"])
def test_file_name_is_one_component(name, tmp_path):
    component = file_name(name, "gripper")
    assert "/" not in component and "\\" not in component and component not in ("", ".", "..")
    assert not component.startswith((".", "-"))
    assert inside(tmp_path, tmp_path / component).parent == tmp_path


@pytest.mark.parametrize("path", ["../x", "/etc/x", ".", "a/../../x"])
def test_inside_refuses_paths_that_leave_the_folder(path, tmp_path):
    with pytest.raises(ValueError, match="not a file inside"):
        inside(tmp_path, tmp_path / path)


GOOD_STUDY = """
budget = 40
[seeds]
root = 1
count = 1
[[run]]
algorithm = "ga"
options = { pop_size = 10 }
"""


@pytest.mark.parametrize("stem", [SCRIPT, "a b", "-x", "naïve"])
def test_study_names_are_safe_folder_names(stem, tmp_path, capsys):
    with pytest.raises(StudyError, match="study name"):
        parse_study(GOOD_STUDY, f"{stem}.toml")
    path = tmp_path / f"{stem}.toml"
    path.write_text(GOOD_STUDY)
    results = tmp_path / "results"
    assert main(["study", "run", str(path), "--results", str(results)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "study name" in err[0] and "Traceback" not in err[0]
    assert not results.exists() or not any(results.iterdir())


def test_ordinary_study_names_are_kept():
    for stem in ("ga", "pareto-stroke", "My_study.2"):
        assert parse_study(GOOD_STUDY, f"{stem}.toml").name == stem


@pytest.mark.parametrize("name", PATH_NAMES)
def test_draw_without_output_writes_in_the_current_folder(name, tmp_path, monkeypatch, capsys):
    gripper = tmp_path / "g.toml"
    write_gripper(tm.paper_gripper("paper").replace(name=name), gripper)
    work = tmp_path / "work" / "here"
    work.mkdir(parents=True)
    monkeypatch.chdir(work)
    before = {p for p in tmp_path.rglob("*")}
    outside = Path("/tmp/tendon-absolute-name-routing.png")
    outside.unlink(missing_ok=True)
    assert main(["draw", "--gripper", str(gripper)]) == 0
    new = {p for p in tmp_path.rglob("*")} - before
    assert new and all(p.parent == work for p in new), sorted(map(str, new))
    assert sorted(p.suffix for p in new) == [".png", ".svg"]
    assert not outside.exists()
    assert "wrote" in capsys.readouterr().out


@pytest.mark.parametrize("name", PATH_NAMES)
def test_explorer_dxf_zip_stays_in_its_temporary_folder(name, tmp_path, monkeypatch):
    import io
    import tempfile

    from tendon_model.explorer.state import drawings_dxf_zip

    scratch = tmp_path / "scratch" / "deep"
    scratch.mkdir(parents=True)
    monkeypatch.setattr(tempfile, "tempdir", str(scratch))
    for old in Path("/tmp").glob("tendon-absolute-name*.dxf"):
        old.unlink()
    g = tm.paper_gripper("paper").replace(name=name)
    data = drawings_dxf_zip(g, g.initial_design, g.design_q)
    left = [p for p in tmp_path.rglob("*") if p.is_file()]
    assert left == [], left  # every file was written inside the temporary folder, which is gone
    assert not list(Path("/tmp").glob("tendon-absolute-name*.dxf"))
    names = zipfile.ZipFile(io.BytesIO(data)).namelist()
    plain = tm.paper_gripper("paper")
    links = zipfile.ZipFile(io.BytesIO(drawings_dxf_zip(plain, plain.initial_design, plain.design_q))).namelist()
    assert len(names) == len(links) and all("/" not in n and not n.startswith(".") for n in names)


def test_reports_show_hostile_names_as_text(tmp_path):
    """A study folder and a gripper named like a script: compare.md and report.md hold no tag."""
    from tendon_model.reports.compare import compare
    from tendon_model.reports.report import write_report
    from tendon_model.studies.sample import write_sample_results

    g = tm.paper_gripper("paper").replace(name=SCRIPT)
    results = tmp_path / "results"
    write_sample_results(results, SCRIPT, seeds=(1, 2), generations=3, population=6, gripper=g)
    md, _ = compare(results)
    compare_text = md.read_text()
    assert _tag_free(compare_text), [line for line in compare_text.splitlines() if not _tag_free(line)]
    assert markdown_text(SCRIPT) in compare_text  # the name is there, as text
    report = write_report(results).read_text()
    assert _tag_free(report), [line for line in report.splitlines() if not _tag_free(line)]


def test_explorer_origins_are_the_hosts_own():
    from tendon_model.cli.explore import websocket_origins

    assert websocket_origins("127.0.0.1", 5006) == ["127.0.0.1:5006", "localhost:5006"]
    lan = websocket_origins("192.168.1.20", 5006, ["http://lab.example:8080/", "other.example"])
    assert lan == [
        "192.168.1.20:5006",
        "127.0.0.1:5006",
        "localhost:5006",
        "lab.example:8080",
        "other.example",
    ]
    every = websocket_origins("0.0.0.0", 5006)
    assert "*" not in every and "0.0.0.0:5006" not in every and "127.0.0.1:5006" in every
    assert all(o.endswith(":5006") for o in every)


@pytest.mark.parametrize("origin", ["", "http://a.example/path", "a b", "user@a.example"])
def test_explorer_bad_allow_origin_is_one_line(origin, capsys):
    assert main(["explore", "--host", "127.0.0.1", "--allow-origin", origin, "--no-browser"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--allow-origin" in err[0]


def test_explorer_warns_what_it_serves_to_whom(monkeypatch, capsys):
    """A non-loopback --host: the warning says what is served, to whom, and which origins may connect."""
    from tendon_model.cli import explore as cli_explore
    from tendon_model.explorer import app

    given = {}

    class Stop(Exception):
        pass

    def fake_serve(explorer, stored, host, port, origins=None, **kwargs):
        given.update(host=host, port=port, origins=origins)
        raise Stop

    monkeypatch.setattr(app, "serve", fake_serve)
    monkeypatch.setattr(cli_explore, "port_is_free", lambda host, port: True)
    args = ["explore", "--host", "10.1.2.3", "--port", "8123", "--allow-origin", "lab.example:80", "--no-browser"]
    with pytest.raises(Stop):
        main(args)
    assert given["origins"] == ["10.1.2.3:8123", "127.0.0.1:8123", "localhost:8123", "lab.example:80"]
    err = capsys.readouterr().err
    assert "warning: serving on 10.1.2.3:8123 to anyone who can reach this address" in err
    assert "gripper 'paper'" in err and "10.1.2.3:8123, 127.0.0.1:8123, localhost:8123, lab.example:80" in err


def test_closed_tab_writes_are_not_reported(caplog):
    """A write to a closed tab's websocket: no traceback and no warning; any other error still reported."""
    import asyncio
    import logging

    pytest.importorskip("panel")
    from tornado.websocket import WebSocketClosedError

    from tendon_model.explorer.app import _quiet_closed_tabs

    loop = asyncio.new_event_loop()
    try:
        _quiet_closed_tabs(loop)
        with caplog.at_level(logging.WARNING):
            loop.call_exception_handler(
                {"message": "Task exception was never retrieved", "exception": WebSocketClosedError()}
            )
            logging.getLogger("bokeh.server.views.ws").warning("Failed sending message as connection was closed")
            logging.getLogger("panel.io.document").warning("Failed sending message as connection was closed")
        assert caplog.records == []
        with caplog.at_level(logging.WARNING):
            loop.call_exception_handler(
                {"message": "Task exception was never retrieved", "exception": RuntimeError("x")}
            )
        assert [r.levelno for r in caplog.records] == [logging.ERROR]
    finally:
        loop.close()
