"""``wmm --version`` prints the version the installed distribution's metadata declares."""

from __future__ import annotations

from importlib.metadata import version

import pytest

from wmm_pin.cli import main


def test_version_is_the_distributions(capsys):
    with pytest.raises(SystemExit) as exited:
        main(["--version"])
    assert exited.value.code == 0
    assert capsys.readouterr().out == f"wmm {version('wmm-pin')}\n"
