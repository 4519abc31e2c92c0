"""The JSON contact-model description behind ``seamctl model``.

Input (one JSON object)::

    {"contacts": [{"point": [x, y, z], "normal": [x, y, z]}, ...],   # 0..5
     "tool_point": [x, y, z],   # optional; used with two contacts
     "i": 0,                    # optional base contact of the three-point basis
     "description": "..."}      # optional free text, ignored

Output (one JSON object, everything in the input coordinates)::

    {"status": "ok" | a core status name, "model": "one_point" | "two_point" |
     "three_point" | "general", "twist_basis": [[wx,wy,wz,vx,vy,vz], ...],
     "wrench_basis": [[Fx,Fy,Fz,Mx,My,Mz], ...], "normal_twists": [...],
     "normal_twists_status": ..., plus per model:
     two contacts:   "seam", "slip", and with a tool point "tool_plane", "distances";
     three contacts: "i", "seams" (pairs (0,1), (0,2), (1,2))}

Which core routine models what: 0, 1, 4 or 5 contacts sc_general_compute()
(0 contacts = free motion, model "general"; 1 contact = "one_point"); two
contacts sc_two_point_compute(); three sc_three_point_compute(). The normal
twists always come from sc_general_compute() with the default metric.

"status" is the first failure among the model, the tool plane and the
distances, so a bad tool point fails the request while the model's bases are
still reported; the failed parts carry their own "status" and null values. On
a model failure the bases are [] and the model's objects are null.

Errors in the input itself (not JSON, wrong types or shapes, a missing
"contacts", more than five contacts, "i" out of range, an unknown key) raise
:class:`InputError`, whose text names the field. Non-finite numbers (the JSON
extensions NaN, Infinity, -Infinity, or literals beyond the double range) are
*not* input errors: they reach the core, which names them
(SC_ERR_NONFINITE_INPUT).
"""

from __future__ import annotations

import json
import math
import numbers
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from seamctl import _core as core

__all__ = ["InputError", "Request", "parse", "compute", "run", "loads", "dumps",
           "EXIT_OK", "EXIT_MODEL_FAILED", "EXIT_BAD_INPUT"]

EXIT_OK = 0            #: the model (and tool plane / distances) succeeded
EXIT_MODEL_FAILED = 3  #: valid input, but the core answered a failure status
EXIT_BAD_INPUT = 2     #: malformed input (the message names the field)

TOP_KEYS = ("contacts", "tool_point", "i", "description")
CONTACT_KEYS = ("point", "normal")
PAIRS = ((0, 1), (0, 2), (1, 2))   # order of sc_three_point::seam


class InputError(ValueError):
    """Malformed input; ``field`` is the JSON path (e.g. ``contacts[1].normal``)."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message


@dataclass(frozen=True)
class Request:
    """A validated ``seamctl model`` input."""
    contacts: tuple[core.Contact, ...]
    tool_point: tuple[float, float, float] | None = None
    i: int = 0


def _type_name(v: Any) -> str:
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "boolean"
    if isinstance(v, str):
        return "string"
    if isinstance(v, Mapping):
        return "object"
    if isinstance(v, list):
        return "array"
    if isinstance(v, numbers.Real):
        return "number"
    return type(v).__name__


def _number(v: Any, path: str) -> float:
    if isinstance(v, bool) or not isinstance(v, numbers.Real):
        raise InputError(path, f"expected a number, got {_type_name(v)}")
    try:
        return float(v)
    except OverflowError:   # an integer literal beyond the double range: infinite
        return (math.inf if v > 0 else -math.inf)


def _vec3(v: Any, path: str) -> tuple[float, float, float]:
    if not isinstance(v, list):
        raise InputError(path, f"expected 3 numbers, got {_type_name(v)}")
    if len(v) != 3:
        raise InputError(path, f"expected 3 numbers, got {len(v)}")
    x, y, z = (_number(c, f"{path}[{k}]") for k, c in enumerate(v))
    return (x, y, z)


def _check_keys(obj: Mapping[str, Any], allowed: tuple[str, ...], path: str) -> None:
    for key in obj:
        if key not in allowed:
            name = key if key.isidentifier() else json.dumps(key)
            where = f"{path}.{name}" if path else name
            raise InputError(where, f"unknown key (expected {', '.join(allowed)})")


def parse(doc: Any) -> Request:
    """Validate a decoded JSON document; raises InputError naming the field."""
    if not isinstance(doc, Mapping):
        raise InputError("input", f"expected a JSON object, got {_type_name(doc)}")
    _check_keys(doc, TOP_KEYS, "")
    if "contacts" not in doc:
        raise InputError("contacts", "missing (expected a list of 0 to 5 contacts)")
    raw = doc["contacts"]
    if not isinstance(raw, list):
        raise InputError("contacts", f"expected a list of contacts, got {_type_name(raw)}")
    if len(raw) > core.MAX_CONTACTS:
        raise InputError("contacts", f"expected 0 to {core.MAX_CONTACTS} contacts, got {len(raw)}")
    contacts = []
    for n, c in enumerate(raw):
        path = f"contacts[{n}]"
        if not isinstance(c, Mapping):
            raise InputError(path, f"expected an object with point and normal, got {_type_name(c)}")
        _check_keys(c, CONTACT_KEYS, path)
        for key in CONTACT_KEYS:
            if key not in c:
                raise InputError(f"{path}.{key}", "missing")
        contacts.append(core.Contact(_vec3(c["point"], f"{path}.point"),
                                     _vec3(c["normal"], f"{path}.normal")))
    if "description" in doc and not isinstance(doc["description"], str):
        raise InputError("description", f"expected a string, got {_type_name(doc['description'])}")
    tool_point = None
    if doc.get("tool_point") is not None:
        tool_point = _vec3(doc["tool_point"], "tool_point")
    i = doc.get("i", 0)
    if isinstance(i, bool) or not isinstance(i, numbers.Integral):
        if isinstance(i, float) and i.is_integer():
            i = int(i)
        else:
            raise InputError("i", f"expected an integer contact index, got {_type_name(i)}")
    limit = max(1, len(contacts))
    if not 0 <= i < limit:
        raise InputError("i", f"expected 0 <= i < {limit} (the number of contacts), got {i}")
    return Request(tuple(contacts), tool_point, int(i))


def _pub(status: str) -> str:
    return "ok" if status == "SC_OK" else status


def _seam_json(seam: core.SeamResult) -> dict[str, Any]:
    ok = seam.ok
    return {
        "sigma": seam.sigma_rad if ok else None,
        "axis": seam.axis if ok else None,
        "d1": seam.d1_m if ok else None,
        "d2": seam.d2_m if ok else None,
        "pd1": seam.pd1 if ok else None,
        "pd2": seam.pd2 if ok else None,
    }


def compute(req: Request) -> dict[str, Any]:
    """The output document of a validated request (raises only LibraryError)."""
    n = len(req.contacts)
    gen = core.general_compute(req.contacts)   # default metric: normal twists, and 0/1/4/5 contacts
    out: dict[str, Any] = {"status": "ok", "model": ""}
    sub: list[str] = []   # statuses of the tool plane and distances, in order

    if n == 2:
        tp = core.two_point_compute(req.contacts)
        model_status = tp.status
        out["model"] = "two_point"
        out["twist_basis"], out["wrench_basis"] = tp.twist, tp.wrench
        if tp.ok:
            out["seam"] = _seam_json(tp.seam)
            out["slip"] = {"twist": tp.slip, "coords": tp.slip_coords}
        else:
            out["seam"] = out["slip"] = None
        if req.tool_point is not None:
            if tp.ok:
                plane = core.tool_plane_compute(req.contacts[0], req.contacts[1], req.tool_point, tp.seam)
                dist = core.two_point_distances(tp, req.tool_point, (0.0, 0.0, 0.0))
                sub += [plane.status, dist.status]
                out["tool_plane"] = {
                    "status": _pub(plane.status),
                    "normal": plane.normal if plane.ok else None,
                    "tilt": plane.tilt_rad if plane.ok else None,
                    "asymmetry": plane.asymmetry_m if plane.ok else None,
                }
                names = ("d1", "tool_z", "p2_x", "along_seam")
                out["distances"] = {"status": _pub(dist.status)}
                out["distances"].update({k: (dist.value[r] if dist.ok else None) for r, k in enumerate(names)})
            else:
                out["tool_plane"] = out["distances"] = None
    elif n == 3:
        th = core.three_point_compute(req.contacts, req.i)
        model_status = th.status
        out["model"] = "three_point"
        out["twist_basis"], out["wrench_basis"] = th.twist, th.wrench
        out["i"] = req.i
        seams = []
        for a, b in PAIRS:
            # Computed pair by pair so that each status is meaningful even when
            # the three-point model fails (its outputs are zeroed then).
            s = core.seam_compute(req.contacts[a], req.contacts[b])
            seams.append({"pair": [a, b], "status": _pub(s.status), **_seam_json(s)})
        out["seams"] = seams
    else:
        model_status = gen.status
        out["model"] = "one_point" if n == 1 else "general"
        out["twist_basis"], out["wrench_basis"] = gen.twist, gen.wrench

    out["normal_twists"] = gen.normal_twist
    out["normal_twists_status"] = _pub(gen.status)
    if model_status != "SC_OK":
        out["twist_basis"], out["wrench_basis"] = [], []
    first_failure = next((s for s in [model_status, *sub] if s != "SC_OK"), "SC_OK")
    out["status"] = _pub(first_failure)
    _assert_finite(out, "output")
    return out


def _assert_finite(obj: Any, path: str) -> None:
    """The core guarantees finite outputs (zeros on failure): check it."""
    if isinstance(obj, float):
        if not math.isfinite(obj):
            raise AssertionError(f"{path}: the core returned a non-finite number ({obj}); "
                                 "this is a core bug, please report the input")
    elif isinstance(obj, Mapping):
        for k, v in obj.items():
            _assert_finite(v, f"{path}.{k}")
    elif isinstance(obj, list):
        for k, v in enumerate(obj):
            _assert_finite(v, f"{path}[{k}]")


def loads(text: str) -> Any:
    """Decode JSON text (NaN and Infinity accepted); InputError if it is not JSON."""
    try:
        return json.loads(text)
    except json.JSONDecodeError as exc:
        raise InputError("input", f"invalid JSON: {exc}") from None
    except RecursionError:
        raise InputError("input", "invalid JSON: nested too deeply") from None
    except ValueError as exc:   # e.g. an integer literal longer than Python's digit limit
        raise InputError("input", f"invalid JSON: {exc}") from None


def dumps(doc: Any, indent: int | None = 2) -> str:
    """Encode an output document; refuses NaN/Infinity (never valid output)."""
    return json.dumps(doc, indent=indent, allow_nan=False)


def run(doc: Any) -> tuple[dict[str, Any], int]:
    """Validate and compute: (output document, exit code 0 or 3). Raises InputError."""
    out = compute(parse(doc))
    return out, (EXIT_OK if out["status"] == "ok" else EXIT_MODEL_FAILED)
