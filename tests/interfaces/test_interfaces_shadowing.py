"""A user's own ``interfaces/`` folder of .msg packages in the cwd does not shadow ours."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path


def test_user_interfaces_folder_does_not_shadow(tmp_path: Path) -> None:
    own = tmp_path / "interfaces" / "my_pkg" / "msg"
    own.mkdir(parents=True)
    (own / "Thing.msg").write_text("int32 x\n")
    (tmp_path / "script.py").write_text(
        "from interfaces.std_msgs.msg import String\nprint(String(data='ok').data)\n"
    )
    code = "from interfaces.std_msgs.msg import String; print(String(data='ok').data)"
    for command in ([sys.executable, "-c", code], [sys.executable, "script.py"]):
        done = subprocess.run(command, cwd=tmp_path, capture_output=True, text=True, check=False)
        assert done.returncode == 0, done.stderr
        assert done.stdout.strip() == "ok"
