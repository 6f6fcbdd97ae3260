"""controllers/ is the code that runs on the lab's machines: it never imports the simulator."""

import ast
from pathlib import Path

FORBIDDEN = {"mujoco", "dm_control", "rcsim"}
CONTROLLERS = Path(__file__).resolve().parents[1] / "controllers"


def test_controllers_import_neither_mujoco_nor_rcsim():
    files = sorted(CONTROLLERS.rglob("*.py"))
    assert files
    for path in files:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                assert name.split(".")[0] not in FORBIDDEN, f"{path}: imports {name}"
