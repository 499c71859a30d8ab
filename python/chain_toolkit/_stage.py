"""What the analyses and fits share: keyword arguments as the CLI's
options, and one stage run into a scratch folder."""
from __future__ import annotations

import os
from typing import Any, Dict, List


def options(kwargs: Dict[str, Any]) -> List[str]:
    """Keyword arguments as command-line options: ``tau_us=50`` is
    ``--tau-us 50``, ``per_member=True`` the flag ``--per-member`` (False
    and None leave an option out), a list or tuple of values is joined
    with commas (``contacts=[0, 19]``: ``--contacts 0,19``), and
    ``where=[...]``, an option the CLI repeats, is given once per value.
    Floats are written in their shortest round-trip form, so the Rust side
    reads the same double."""
    argv: List[str] = []
    for name, value in kwargs.items():
        flag = "--" + name.replace("_", "-")
        if value is None or value is False:
            continue
        # `--name=value`: a value that starts with `-` (a negative time)
        # stays the option's value.
        if value is True:
            argv.append(flag)
        elif name == "where":
            for v in [value] if isinstance(value, str) else value:
                argv.append(f"{flag}={v}")
        elif isinstance(value, (list, tuple)):
            argv.append(f"{flag}={','.join(_text(v) for v in value)}")
        else:
            argv.append(f"{flag}={_text(value)}")
    return argv


def _text(value: Any) -> str:
    if isinstance(value, float):
        return repr(value)
    if isinstance(value, os.PathLike):
        return os.fspath(value)
    return str(value)
