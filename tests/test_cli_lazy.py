"""``diphorm COMMAND`` registers (imports) only the module of that command."""

from __future__ import annotations

import subprocess
import sys

import pytest

from diphorm.core import cli


def _commands(parser) -> set:
    sub = next(a for a in parser._actions if a.dest == "command")
    return set(sub.choices)


def test_the_command_map_matches_what_the_modules_register():
    assert _commands(cli.build_parser()) == set(cli.COMMAND_MODULE_OF)
    for module in cli.COMMAND_MODULES:
        mine = {c for c, m in cli.COMMAND_MODULE_OF.items() if m == module}
        assert _commands(cli.build_parser(module)) == mine, module


@pytest.mark.parametrize("argv, absent", [
    (["dic", "--help"], "diphorm.core.pipeline"),  # the run's machinery
    (["--help"], None),
])
def test_a_command_imports_only_its_module(argv, absent):
    code = ("import sys\nfrom diphorm.core.cli import main\ntry:\n    main(%r)\n"
            "except SystemExit:\n    pass\nprint(sorted(m for m in sys.modules "
            "if m.startswith('diphorm.core.cli.')))\nprint('diphorm.core.pipeline' in "
            "sys.modules)" % (argv,))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.splitlines()
    loaded = eval(out[-2])  # noqa: S307 (our own printed list)
    if absent:
        assert loaded == ["diphorm.core.cli.dic", "diphorm.core.cli.stabilise"]
        assert out[-1] == "False"
    else:  # the top-level help lists every command
        assert {f"diphorm.core.cli.{m}" for m in cli.COMMAND_MODULES} <= set(loaded)


def test_an_unknown_command_lists_every_command(capsys):
    with pytest.raises(SystemExit):
        cli.main(["nosuch"])
    err = capsys.readouterr().err
    assert "invalid choice: 'nosuch'" in err and "'export'" in err and "'dic'" in err
