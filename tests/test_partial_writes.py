"""Files that belong together are written all or none, a failure says which files were not written,
and the temporaries of a write cut short (an error, or kill -9) are removed: by the writer, or by
`tendon clean`."""

from __future__ import annotations

import errno
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

from tendon_model.cli.app import main
from tendon_model.io import PartialWrite, atomic_paths
from tendon_model.paths import ensure_results_dir


def _full_disk():
    return OSError(errno.ENOSPC, "No space left on device")


def _temporaries(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.rglob(".*.tmp"))


def _second_write_fails(real, target_of):
    """``real`` wrapped: the second write of a temporary (``target_of(args)``) writes a little of
    its file, then fails as a full disk does."""
    calls = []

    def wrapped(*args, **kwargs):
        target = Path(target_of(args))
        if target.name.endswith(".tmp"):
            calls.append(target)
            if len(calls) == 2:
                target.write_bytes(b"half a file")
                raise _full_disk()
        return real(*args, **kwargs)

    return wrapped


@pytest.mark.parametrize("fmt", ["dxf", "svg"])
def test_an_export_per_link_that_fails_part_way_changes_no_file(tmp_path, capsys, monkeypatch, fmt):
    """The old code had replaced the first link's file before the second failed (new beside old), and
    the DXF writer's fixed temporary name (.NAME.tmp) stayed behind."""
    argv = ["export", "--gripper", "paper", "--design", "initial", "--format", fmt, "--output", str(tmp_path / "f")]
    assert main(argv) == 0
    written = sorted(tmp_path.glob(f"f-*.{fmt}"))
    assert len(written) >= 2, "the paper finger has a drawing per link"
    for path in written:
        path.write_text("old drawing")
    capsys.readouterr()
    if fmt == "dxf":
        from ezdxf.document import Drawing

        monkeypatch.setattr(Drawing, "saveas", _second_write_fails(Drawing.saveas, lambda a: a[1]))
    else:
        monkeypatch.setattr(Path, "write_text", _second_write_fails(Path.write_text, lambda a: a[0]))
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert "No space left on device" in err and "not written" in err and "no file changed" in err
    assert all(str(p) in err for p in written)
    assert [p.read_text() for p in written] == ["old drawing"] * len(written)
    assert _temporaries(tmp_path) == []


def test_draw_that_fails_on_the_svg_keeps_the_old_png(tmp_path, capsys, monkeypatch):
    """The old code renamed the new PNG into place before the SVG failed: a new PNG beside an old SVG."""
    from matplotlib.figure import Figure

    stem = tmp_path / "finger"
    for suffix in (".png", ".svg"):
        stem.with_suffix(suffix).write_text("old")
    real = Figure.savefig

    def savefig(self, fname, *args, **kwargs):
        if kwargs.get("format") == "svg":
            Path(fname).write_bytes(b"<svg")
            raise _full_disk()
        return real(self, fname, *args, **kwargs)

    monkeypatch.setattr(Figure, "savefig", savefig)
    assert main(["draw", "--design", "initial", "--output", str(stem)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "Traceback" not in err
    assert f"not written: {stem}.png, {stem}.svg" in err
    assert stem.with_suffix(".png").read_text() == "old" and stem.with_suffix(".svg").read_text() == "old"
    assert _temporaries(tmp_path) == []


def test_a_rename_that_fails_part_way_names_what_was_and_was_not_written(tmp_path, monkeypatch):
    targets = [tmp_path / "a.png", tmp_path / "a.svg"]
    real = os.replace

    def replace(src, dst):
        if str(dst).endswith(".svg"):
            raise OSError(errno.EROFS, "Read-only file system")
        return real(src, dst)

    monkeypatch.setattr(os, "replace", replace)
    with pytest.raises(PartialWrite) as caught:
        with atomic_paths(targets) as temporaries:
            for tmp in temporaries:
                tmp.write_text("new")
    assert str(caught.value).endswith(f"not written: {targets[1]}; written (new): {targets[0]}")
    assert targets[0].read_text() == "new" and not targets[1].exists()
    assert _temporaries(tmp_path) == []


HOLD = """
import sys, time
from tendon_model.io import atomic_path
with atomic_path(sys.argv[1]) as tmp:
    tmp.write_bytes(b"half a figure")
    print("writing", flush=True)
    time.sleep(60)
"""


def test_clean_removes_the_temporary_a_kill_9_left_in_a_sub_folder(tmp_path, capsys):
    """kill -9 during an atomic write into a folder of the results folder (a `tendon draw --output
    results/drawings/finger`) leaves .finger.png.RANDOM.tmp; the old clean looked only at the top."""
    results = ensure_results_dir(tmp_path / "r")
    drawings = results / "drawings"
    drawings.mkdir()
    (drawings / "finger.png").write_text("mine")
    proc = subprocess.Popen(
        [sys.executable, "-c", HOLD, str(drawings / "finger.png")], stdout=subprocess.PIPE, text=True
    )
    assert proc.stdout.readline().strip() == "writing"
    proc.send_signal(signal.SIGKILL)
    proc.wait(timeout=30)
    (left,) = drawings.glob(".finger.png.*.tmp")
    assert main(["clean", "--results", str(results)]) == 0
    out = capsys.readouterr().out
    assert f"drawings/{left.name}" in out and "kept (not generated by tendon): drawings" in out
    assert not left.exists() and (drawings / "finger.png").read_text() == "mine"
