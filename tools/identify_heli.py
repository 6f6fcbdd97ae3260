"""Identify the mCX2 plant's model (6.5) on MuJoCo and write it for the controllers.

Runs the step experiments of rcsim.identify, prints the fit against the plant's own
numbers and the thesis' identified values (6.38), and writes scenarios/mcx2_identified.json,
the file the helicopter controllers load their model from.

    python tools/identify_heli.py
"""

from __future__ import annotations

import json
from pathlib import Path

import mujoco

from rcsim.devices.helicopter import PlantParams
from rcsim.identify import identify
from rcsim.paths import model_file

THESIS_6_38 = {
    "kx": -0.5,
    "ky": -0.4,
    "kpsi": -5.0,
    "bx": 17.7,
    "by": 20.9,
    "bz": 17.8,
    "bpsi": 111.0,
}


def main() -> None:
    model = mujoco.MjModel.from_xml_path(str(model_file("mcx2/scene.xml")))
    plant = PlantParams.from_model(model).gains()
    fit = identify(model)
    print(f"{'':6s} {'fit':>9s} {'plant':>9s} {'(6.38)':>9s} {'error':>7s}")
    for k, v in fit.items():
        print(
            f"{k:6s} {v:9.3f} {plant[k]:9.3f} {THESIS_6_38[k]:9.3f} "
            f"{100 * (v - plant[k]) / plant[k]:6.1f}%"
        )
    out = Path(__file__).resolve().parents[1] / "scenarios" / "mcx2_identified.json"
    out.write_text(
        json.dumps({"source": "tools/identify_heli.py on models/mcx2", **fit}, indent=2) + "\n"
    )
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
