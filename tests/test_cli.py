"""argv handling of the ``tendon`` parser: negative values are values, usage errors are one line.

The negative-value handling overrides argparse's private ``_parse_optional``; these tests pin
its behaviour on every parser of the tree, so an argparse change that breaks it shows here.
"""

import argparse

import pytest

from tendon_model.cli.app import build_parser, main

NEGATIVE_VALUES = ["-1", "-1.5", "-1e-3", "-2.5E+1", "-.5", "-inf", "-Infinity", "-nan", "-pi", "-pi/2", "-3pi/8"]
NEGATIVE_VALUES += ["-0.5*pi", "-PI/4", "-pi/0", "-1.5e0pi/2.5", "-90deg", "-22.5°"]
OPTIONS = ["-h", "--help", "--design", "--q", "--gripper", "--version", "-x", "--nope", "-pie", "-1x"]


def all_parsers(parser):
    yield parser
    for action in parser._actions:
        if isinstance(action, argparse._SubParsersAction):
            for sub in action.choices.values():
                yield from all_parsers(sub)


def test_every_parser_takes_negative_numbers_and_angles_for_values():
    parsers = list(all_parsers(build_parser()))
    assert len(parsers) > 5  # tendon, its commands and `study`'s subcommands
    for parser in parsers:
        for value in NEGATIVE_VALUES:
            assert parser._parse_optional(value) is None, (parser.prog, value)
        for option in OPTIONS:
            assert parser._parse_optional(option) is not None, (parser.prog, option)


@pytest.mark.parametrize("value", ["-pi/2", "-3pi/8", "-0.5*pi", "-1e-3", "-.5", "-pi", "-inf"])
def test_negative_angle_after_an_option_is_its_value(value):
    args = build_parser().parse_args(["evaluate", "--q", value, value, value])
    assert args.q == [value, value, value]


def test_negative_design_values_are_values():
    values = ["-inf", "-1e-3", "-.5", "-pi/4", "-nan", "-10", "4.75", "-5.61"]
    args = build_parser().parse_args(["evaluate", "--design", *values, "--design", "initial"])
    assert args.design == [values, ["initial"]]


def test_options_are_still_options():
    args = build_parser().parse_args(["evaluate", "--design", "initial", "--q", "-pi/2", "0", "--output", "t.csv"])
    assert args.design == [["initial"]] and args.q == ["-pi/2", "0"] and args.output == "t.csv"
    args = build_parser().parse_args(["evaluate", "--gripper", "three-phalanx", "--grid", "3"])
    assert args.gripper == "three-phalanx" and args.grid == 3 and args.q is None


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["evaluate", "--nope"], "--nope"),
        (["evaluate", "--q"], "--q"),
        (["evaluate", "--theta1", "0"], "--theta1"),
        (["evaluate", "--grid", "2.5"], "--grid"),
        (["evaluate", "--gripper", "other"], "--gripper"),
        (["evaluate", "--preset", "other"], "--gripper"),
        (["calibrate", "--gripper", "other"], "--gripper"),
        (["reproduce", "--gripper", "other"], "--gripper"),
        ([], "COMMAND"),
        (["nocommand"], "nocommand"),
    ],
)
def test_usage_errors_are_one_line_and_exit_2(capsys, argv, needle):
    assert main(argv) == 2
    out, err = capsys.readouterr()
    assert needle in err and "Traceback" not in err and out == ""
    assert len(err.strip().splitlines()) == 1


def test_help_and_version_return_0(capsys):
    assert main(["--version"]) == 0
    assert "tendon" in capsys.readouterr().out
    assert main(["evaluate", "--help"]) == 0
    out = capsys.readouterr().out
    assert "--q ANGLE [ANGLE ...]" in out and "--gripper FILE_OR_PRESET" in out


def one_value_options():
    """(command path, option) for every one-value option of every subcommand."""
    out = []

    def walk(parser, path):
        for action in parser._actions:
            if isinstance(action, argparse._SubParsersAction):
                for name, sub in action.choices.items():
                    walk(sub, [*path, name])
            elif isinstance(action, argparse._StoreAction) and action.option_strings and action.nargs is None:
                out.append((tuple(path), action.option_strings[-1]))

    walk(build_parser(), [])
    return out


@pytest.mark.parametrize(("path", "option"), one_value_options())
def test_option_equals_double_dash_is_a_usage_error(capsys, path, option):
    """Python 3.11's argparse turned `--results=--` into [] and a TypeError traceback."""
    positional = {("study", "run"): ["studies/ga.toml"], ("study", "show"): ["studies/ga.toml"]}
    assert main([*path, *positional.get(path, []), f"{option}=--"]) == 2
    err = capsys.readouterr().err
    assert option in err and len(err.strip().splitlines()) == 1
