"""Where the packaged data live: ``assets/`` beside the package in a checkout, inside it when
installed from a wheel."""

from __future__ import annotations

from pathlib import Path

_HERE = Path(__file__).resolve().parent
ASSETS = _HERE / "assets" if (_HERE / "assets").is_dir() else _HERE.parent / "assets"
MJCF = ASSETS / "sidestick.xml"
TORQUE_MAP = ASSETS / "torque_map.json"
REFERENCE_DESIGN = ASSETS / "designs" / "reference.json"
