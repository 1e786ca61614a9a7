"""``make clean`` / ``tendon clean``: delete what the tool generated in a results folder, and nothing else.

Why a Python helper rather than ``find $(RESULTS) -mindepth 1 ! -name README.md -exec rm -rf {} +``:
that one line deleted the whole checkout, ``.git`` included, for ``RESULTS=`` (``find`` with no path
searches ``.``), and an unrelated folder's files for a ``RESULTS`` with a space in it (two paths).
Refusing bad folders needs a few checks on resolved paths, which are plain here and hard to get right
in a recipe. This file needs only the standard library, so ``make clean`` runs it with any Python
(``python -I tendon_model/cli/clean.py RESULTS``), with or without the venv.

Refused (exit status 2, one line on stderr, nothing deleted):

* an empty path;
* ``/``, the checkout itself or any folder that contains it (``.``, ``..``, the home folder...),
  and the current folder or any folder that contains it;
* a path that is a file;
* a folder the tool did not create (see below).

A path that does not exist has nothing to clean (exit status 0).

How "created by the tool" is recognised: a results folder is either the checkout's own
``results/`` (tracked in git with only its README.md; everything else in it is generated and
git-ignored), or a folder holding the marker file ``.tendon-results``
(:data:`tendon_model.paths.RESULTS_MARKER`). :func:`tendon_model.paths.ensure_results_dir` writes
the marker when a command (``tendon reproduce``, ``study run``, ``report``) creates a results folder
or first writes into an empty one. It does not mark a folder that already held other files, so the
tool never claims one it did not make. A marker, rather than guessing from the contents, because the
names the tool writes (``report.md``, ``figures/``) are common: a folder of someone's own figures
must not look like ours. (A results folder from before the marker existed is refused; if it is one,
``touch FOLDER/.tendon-results``.)

What is deleted, even in a recognised folder, is only what the tool writes: the study folders (a
sub-folder holding ``parts/`` or ``runs.parquet``, removed whole), ``reproduction.*``, ``compare.*``,
``figures/``, ``sensitivity/``, ``bound_costs.parquet``, ``report.md`` and temporary files of interrupted
atomic writes (``.*.tmp``, at the top and in any folder below it, such as a ``tendon draw`` or
``tendon export`` output folder). README.md,
the marker and anything else are kept, and the kept entries are named.
"""

from __future__ import annotations

import argparse
import fnmatch
import os
import shutil
import sys
from pathlib import Path

if __package__:
    from ..paths import PROJECT_ROOT, RESULTS_MARKER, results_dir
else:  # run as a file by `make clean` (python -I: no script folder on sys.path): paths.py is standard library only
    import importlib.util

    _spec = importlib.util.spec_from_file_location("_tendon_paths", Path(__file__).parent.parent / "paths.py")
    _paths = importlib.util.module_from_spec(_spec)
    _spec.loader.exec_module(_paths)
    PROJECT_ROOT, RESULTS_MARKER, results_dir = _paths.PROJECT_ROOT, _paths.RESULTS_MARKER, _paths.results_dir

__all__ = ["CleanRefused", "GENERATED_FILES", "check_results_dir", "generated_entries", "clean", "main", "register"]

GENERATED_FILES = ("reproduction.*", "compare.*", "bound_costs.parquet", "report.md", ".*.tmp")
"""Name patterns of the files the tool writes at the top of a results folder."""
GENERATED_DIRS = ("figures", "sensitivity")
KEEP = ("README.md", RESULTS_MARKER)


class CleanRefused(ValueError):
    """The folder is not one to clean; nothing was deleted. (A ValueError: ``tendon`` prints it, exit 2.)"""


def _is_study_folder(path: Path) -> bool:
    return path.is_dir() and not path.is_symlink() and ((path / "parts").is_dir() or (path / "runs.parquet").is_file())


def check_results_dir(path: str | os.PathLike) -> Path | None:
    """The resolved results folder ``path`` if it may be cleaned; None if it does not exist.

    Raises
    ------
    CleanRefused
        ``path`` is empty, ``/``, the checkout or the current folder or one that contains either,
        a file, or a folder the tool did not create (module docstring). Nothing is deleted here.
    """
    text = os.fspath(path)
    if not text.strip():
        raise CleanRefused("refusing to clean an empty results path (RESULTS is empty); nothing was deleted")
    target = Path(text).resolve()
    for name, protected in (("the checkout", PROJECT_ROOT.resolve()), ("the current folder", Path.cwd().resolve())):
        if target == protected or target in protected.parents:
            what = name if target == protected else f"a folder that contains {name} ({protected})"
            raise CleanRefused(f"refusing to clean {text!r}: it is {what}; nothing was deleted")
    if not target.exists():
        return None
    if not target.is_dir():
        raise CleanRefused(f"refusing to clean {text!r}: it is not a folder; nothing was deleted")
    if target != (PROJECT_ROOT / "results").resolve() and not (target / RESULTS_MARKER).is_file():
        raise CleanRefused(
            f"refusing to clean {text!r}: not a results folder made by tendon (no {RESULTS_MARKER} in it); "
            f"nothing was deleted (if it is one, create the file {RESULTS_MARKER} in it)"
        )
    return target


def generated_entries(folder: Path) -> tuple[list[Path], list[Path]]:
    """(entries the tool generated, other entries) at the top of the results folder ``folder``."""
    generated, other = [], []
    for entry in sorted(folder.iterdir()):
        name = entry.name
        if name in KEEP:
            continue
        if entry.is_file() and any(fnmatch.fnmatchcase(name, p) for p in GENERATED_FILES):
            generated.append(entry)
        elif (name in GENERATED_DIRS and entry.is_dir() and not entry.is_symlink()) or _is_study_folder(entry):
            generated.append(entry)
        else:
            other.append(entry)
    # a kill -9 during an atomic write leaves its temporary (.NAME.RANDOM.tmp) wherever the tool wrote
    for entry in list(other):
        if entry.is_dir() and not entry.is_symlink():
            generated.extend(_temporaries(entry))
    return generated, other


def _temporaries(folder: Path) -> list[Path]:
    """The ``.*.tmp`` files in ``folder`` and its sub-folders (symlinked folders not followed)."""
    found = []
    for root, dirs, files in os.walk(folder):
        dirs[:] = sorted(d for d in dirs if not (Path(root) / d).is_symlink())
        found.extend(Path(root) / f for f in sorted(files) if fnmatch.fnmatchcase(f, ".*.tmp"))
    return [p for p in found if p.is_file() and not p.is_symlink()]


def clean(path: str | os.PathLike, dry_run: bool = False, log=print) -> list[Path]:
    """Delete the generated entries of the results folder ``path`` (checked first); return them.

    With ``dry_run`` nothing is deleted. Raises :class:`CleanRefused` (nothing deleted) for a
    folder :func:`check_results_dir` refuses.
    """
    folder = check_results_dir(path)
    if folder is None:
        log(f"nothing to clean: {os.fspath(path)!r} does not exist")
        return []
    generated, other = generated_entries(folder)
    names = ", ".join(e.relative_to(folder).as_posix() + ("/" if e.is_dir() else "") for e in generated)
    for entry in generated if not dry_run else ():
        if entry.is_dir():  # generated_entries lists no symlinked folder
            shutil.rmtree(entry)
        else:
            entry.unlink()
    verb = "would remove" if dry_run else "removed"
    log(f"{verb} from {folder}: {names}" if generated else f"nothing to clean in {folder}")
    if other:
        log(f"kept (not generated by tendon): {', '.join(e.name for e in other)}")
    return generated


def _add_arguments(parser: argparse.ArgumentParser, positional: bool) -> None:
    if positional:
        parser.add_argument("results", metavar="RESULTS", help="results folder to clean")
    else:
        parser.add_argument("--results", metavar="DIR", help="results folder (default: ./results or $TENDON_RESULTS)")
    parser.add_argument("-n", "--dry-run", action="store_true", help="list what would be removed; delete nothing")


def _run(args) -> int:
    # the text as given: results_dir("") would be Path("."), and an empty RESULTS must be refused as empty
    clean(results_dir() if args.results is None else args.results, dry_run=args.dry_run)
    return 0


def register(subparsers) -> None:
    """Add ``clean`` to the ``tendon`` command line."""
    p = subparsers.add_parser(
        "clean",
        help="delete generated results (study folders, reproduction.*, compare.*, figures/, report.md)",
        description=(__doc__ or "").split("\n\n", 1)[0].replace("``", ""),
    )
    _add_arguments(p, positional=False)
    p.set_defaults(func=_run)


def main(argv: list[str] | None = None) -> int:
    """``python -I tendon_model/cli/clean.py RESULTS``, as ``make clean`` runs it: exit 0, or 2 if refused."""
    parser = argparse.ArgumentParser(prog="tendon clean", description="Delete generated results; see the docstring.")
    _add_arguments(parser, positional=True)
    args = parser.parse_args(argv)
    try:
        return _run(args)
    except (CleanRefused, OSError) as exc:
        print(f"tendon clean: error: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
