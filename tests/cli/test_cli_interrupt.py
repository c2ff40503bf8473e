"""Early Ctrl-C is one line and exit status 130, never a traceback; a bad --max-frequency
is one line and exit status 2. Interrupts are driven by what the process has done (an
import reached, a progress line printed), never by a sleep."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

import pytest

import millvib.cli.commands as commands
from millvib.cli import main

#: Raises KeyboardInterrupt when the command modules are imported (start-up), then runs the
#: CLI the way the console script does.
_INTERRUPT_AT_IMPORT = """
import sys

class Stop:
    def find_spec(self, name, path=None, target=None):
        if name == "millvib.cli.commands":
            raise KeyboardInterrupt
        return None

sys.meta_path.insert(0, Stop())
from millvib.cli import main
sys.exit(main(["frequencies"]))
"""


def test_ctrl_c_during_start_up_is_one_line():
    proc = subprocess.run([sys.executable, "-c", _INTERRUPT_AT_IMPORT], capture_output=True,
                          text=True, timeout=120, check=False)
    assert proc.returncode == 130
    assert proc.stderr == "error: interrupted\n"
    assert proc.stdout == ""


def test_ctrl_c_before_work_starts_is_one_line(monkeypatch, capsys):
    def interrupted(config):
        raise KeyboardInterrupt

    monkeypatch.setattr(commands, "load", interrupted)
    assert main(["frequencies"]) == 130
    captured = capsys.readouterr()
    assert captured.err.strip() == "error: interrupted" and captured.out == ""


@pytest.mark.skipif(os.name != "posix", reason="SIGINT to a child process")
def test_sigint_while_simulating_is_one_line(tmp_path):
    """SIGINT once the run has printed its first progress line (reference engine: it
    reports every 1000 steps, and 2 s of simulated time are ~55,000 steps)."""
    out = tmp_path / "run.nc"
    code = "import sys; from millvib.cli import main; sys.exit(main())"
    proc = subprocess.Popen(
        [sys.executable, "-c", code, "simulate", "--backend", "reference", "--duration", "2",
         "--out", str(out)], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert proc.stderr is not None
        first = proc.stderr.readline()
        assert first.startswith("simulating:"), first
        proc.send_signal(signal.SIGINT)
        stdout, rest = proc.communicate(timeout=120)
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
    assert proc.returncode == 130
    lines = [ln for ln in rest.splitlines() if not ln.startswith("simulating:")]
    assert lines == ["error: interrupted"]
    assert stdout == ""
    assert not out.exists()  # nothing half-written


@pytest.mark.parametrize("value", ["-5", "0", "nan", "inf"])
def test_plot_bad_max_frequency_is_one_line(tmp_path, millvib_cli, value):
    figure = tmp_path / "f.png"
    result = millvib_cli(["plot", str(tmp_path / "any.nc"), "--plot", str(figure),
                          "--max-frequency", value])
    assert result.code == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "--max-frequency" in lines[0] and value in lines[0]
    assert not figure.exists()
