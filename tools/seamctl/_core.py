"""ctypes binding of the seamctl C core (``libseamctl.so``, double precision).

The ``C*`` classes mirror the C structs of ``include/seamctl/*.h`` field by
field (``sc_real`` is ``double``; the library is refused when it was built
with ``-DSC_REAL_FLOAT``). The lower-case functions wrap the core routines and
return plain lists and dataclasses. Model statuses are results, not errors:
every result carries ``status``, the core's status name (``"SC_OK"``,
``"SC_ERR_PARALLEL_PLANES"``, ...), and the core guarantees all-zero outputs
on failure. Python-side problems (a vector of the wrong length, a string where
a number belongs, more columns than a basis holds) raise ``TypeError`` or
``ValueError`` before the core is called.

Conventions are the core's (see core.h): twists ``[w; v]`` with ``v`` the
velocity of the body point at the origin, wrenches ``[F; M]`` with the moment
about the origin, lengths in metres. A basis is a sequence of 0..6 screws,
each six numbers (so a numpy array of shape (n, 6) holds J transposed).

The library is located through the environment variable ``SEAMCTL_LIB``, else
at ``<repository root>/build/lib/libseamctl.so`` relative to this file (a
development checkout, built by `make`), else as the package's own copy
``seamctl/lib/libseamctl.so`` (an installed wheel); it is loaded on first use,
so importing this module never fails.
"""

from __future__ import annotations

import ctypes
import math
import numbers
import os
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

__all__ = [
    "STATUS_NAMES", "MAX_CONTACTS", "MAX_DOF", "DEFAULT_LENGTH_M",
    "SP_WX", "SP_WY", "SP_WZ", "SP_VX", "SP_VY", "SP_VZ",
    "LibraryError", "library_path", "load_library", "ur5e_fk_jacobian", "KinematicsResult", "CArm",
    "CContact", "CBasis", "CFrame", "CMetric", "CSeam", "CToolPlane", "CTwoPoint",
    "CThreePoint", "CDistances", "CGeneral", "CLocalSpec",
    "Contact", "Frame", "Metric", "SetPoints",
    "SeamResult", "ToolPlaneResult", "TwoPointResult", "ThreePointResult", "GeneralResult",
    "DistancesResult", "MetricResult", "RankResult", "SpanResult", "TwistResult",
    "QdotResult", "ForceResult", "FrameResult",
    "status_name", "real_is_float", "reals",
    "seam_compute", "tool_plane_compute", "two_point_compute", "three_point_compute",
    "general_compute", "metric_default", "basis_rank", "basis_same_span",
    "motion_global", "motion_local", "motion_project", "two_point_distances",
    "three_point_distances", "motion_from_distance_rates", "force_identify",
    "twist_to_parent", "twist_to_child", "wrench_to_parent", "wrench_to_child",
    "contact_frame",
]

# ---- constants mirrored from the headers -------------------------------------

#: Names of ``sc_status`` values 0.. in enum order (core.h); index = code.
STATUS_NAMES: tuple[str, ...] = (
    "SC_OK",
    "SC_ERR_NULL_ARG",
    "SC_ERR_NONFINITE_INPUT",
    "SC_ERR_ZERO_NORMAL",
    "SC_ERR_NONUNIT_NORMAL",
    "SC_ERR_BAD_COUNT",
    "SC_ERR_BAD_INDEX",
    "SC_ERR_BAD_PARAM",
    "SC_ERR_PARALLEL_PLANES",
    "SC_ERR_COINCIDENT_POINTS",
    "SC_ERR_TOOL_PARALLEL_TO_SEAM",
    "SC_ERR_COLLINEAR_POINTS",
    "SC_ERR_SEAM_IN_THIRD_PLANE",
    "SC_ERR_NO_ROTATION_AXIS",
    "SC_ERR_DEPENDENT_CONTACTS",
    "SC_ERR_DEPENDENT_BASIS",
    "SC_ERR_OVERSPECIFIED",
    "SC_ERR_CONTRADICTORY",
    "SC_ERR_SINGULAR",
    "SC_ERR_NONFINITE_RESULT",
    # protocol and port layer (outside the contact-model core)
    "SC_ERR_RANGE",
    "SC_ERR_BAD_FRAME",
    "SC_ERR_CRC",
    "SC_ERR_COUNTER",
    "SC_ERR_TIMEOUT",
    "SC_ERR_IO",
    "SC_ERR_NO_INTERFACE",
    "SC_ERR_NOT_FD",
    "SC_ERR_BUS_OFF",
    "SC_ERR_BAD_CONFIG",
    "SC_ERR_MAC",
    "SC_ERR_FRESHNESS",
)
MAX_CONTACTS = 5        #: SC_MAX_CONTACTS
MAX_DOF = 6             #: SC_MAX_DOF
DEFAULT_LENGTH_M = 0.1  #: SC_DEFAULT_LENGTH_M
# Set-point component bits of a local specification (motion.h), task-frame axes.
SP_WX, SP_WY, SP_WZ, SP_VX, SP_VY, SP_VZ = (1 << b for b in range(6))

# ---- the C structs --------------------------------------------------------------

_real = ctypes.c_double
_Vec3 = _real * 3
_Vec6 = _real * 6
_status_t = ctypes.c_int   # sc_status: an enum, int-sized, values 0..SC_STATUS_COUNT-1


class CContact(ctypes.Structure):
    """sc_contact (core.h)."""
    _fields_ = [("point", _Vec3), ("normal", _Vec3)]


class CBasis(ctypes.Structure):
    """sc_basis (core.h): col[0..n-1] are screws."""
    _fields_ = [("n", ctypes.c_uint), ("col", _Vec6 * MAX_DOF)]


class CFrame(ctypes.Structure):
    """sc_frame (core.h): rot[r][c] = component r of axis c."""
    _fields_ = [("rot", _Vec3 * 3), ("origin", _Vec3)]


class CArm(ctypes.Structure):
    """sc_arm (kinematics.h): DH parameters, limits and link inertia of a 6R arm."""
    _fields_ = [(n, _Vec6) for n in ("a_m", "d_m", "alpha_rad", "offset_rad", "q_min_rad", "q_max_rad",
                                     "qd_max_rad_s", "torque_max_nm", "mass_kg")] + [("com_m", _Vec3 * 6)]


class CMetric(ctypes.Structure):
    """sc_metric (core.h)."""
    _fields_ = [("length_m", _real), ("origin", _Vec3)]


class CSeam(ctypes.Structure):
    """sc_seam (seam.h)."""
    _fields_ = [
        ("sigma_rad", _real), ("axis", _Vec3), ("pd1", _Vec3), ("pd2", _Vec3),
        ("d1_m", _real), ("d2_m", _real), ("p_par", _Vec3),
        ("sin_sigma", _real), ("cos_sigma", _real),
        ("frame1", CFrame), ("frame2", CFrame),
    ]


class CToolPlane(ctypes.Structure):
    """sc_tool_plane (seam.h)."""
    _fields_ = [("normal", _Vec3), ("tilt_rad", _real), ("asymmetry_m", _real)]


class CTwoPoint(ctypes.Structure):
    """sc_two_point (two_point.h)."""
    _fields_ = [
        ("contact", CContact * 2), ("seam", CSeam),
        ("twist_par", CBasis), ("twist", CBasis),
        ("wrench_par", CBasis), ("wrench", CBasis),
        ("slip", _Vec6), ("slip_par", _Vec6), ("slip_coords", _real * 4),
    ]


class CThreePoint(ctypes.Structure):
    """sc_three_point (three_point.h)."""
    _fields_ = [
        ("contact", CContact * 3),
        ("i", ctypes.c_uint), ("j", ctypes.c_uint), ("k", ctypes.c_uint),
        ("seam", CSeam * 3), ("seam_status", _status_t * 3),
        ("roll_point", _Vec3 * 2), ("roll_axis", _Vec3 * 2),
        ("screw_pitch_m", _real * 2), ("rot_axis", _Vec3),
        ("twist", CBasis), ("wrench", CBasis),
    ]


class CDistances(ctypes.Structure):
    """sc_distances (two_point.h)."""
    _fields_ = [("n", ctypes.c_uint), ("value", _real * 4), ("rate", (_real * 4) * 4)]


class CGeneral(ctypes.Structure):
    """sc_general (general.h)."""
    _fields_ = [
        ("n_contacts", ctypes.c_uint), ("contact", CContact * MAX_CONTACTS),
        ("metric", CMetric), ("twist", CBasis), ("wrench", CBasis),
        ("normal_twist", CBasis),
    ]


class CLocalSpec(ctypes.Structure):
    """sc_local_spec (motion.h)."""
    _fields_ = [
        ("n_contacts", ctypes.c_uint), ("task_frame", CFrame * MAX_CONTACTS),
        ("mask", ctypes.c_uint * MAX_CONTACTS), ("value", _Vec6 * MAX_CONTACTS),
    ]


# ---- loading the library ---------------------------------------------------------


class LibraryError(RuntimeError):
    """The core library is missing, incompatible, or lacks a routine."""


#: The copy a wheel carries as package data (tools/setup.py puts it there).
PACKAGED_LIB = Path(__file__).resolve().parent / "lib" / "libseamctl.so"
#: The library of a development checkout, built by `make`.
REPO_LIB = Path(__file__).resolve().parent.parent.parent / "build" / "lib" / "libseamctl.so"


def library_path() -> Path:
    """Where the core library is looked for: $SEAMCTL_LIB, else the
    repository's build/lib/libseamctl.so (:data:`REPO_LIB`), else the
    package's copy (:data:`PACKAGED_LIB`, present in an installed wheel).
    When neither exists, REPO_LIB (whose error message says how to build it)."""
    env = os.environ.get("SEAMCTL_LIB")
    if env:
        return Path(env)
    return PACKAGED_LIB if PACKAGED_LIB.is_file() and not REPO_LIB.is_file() else REPO_LIB


_P = ctypes.POINTER
_dp = _P(_real)
_SIGNATURES: dict[str, tuple[Any, list[Any]]] = {
    "sc_status_name": (ctypes.c_char_p, [_status_t]),
    "sc_real_is_float": (ctypes.c_int, []),
    "sc_seam_compute": (_status_t, [_P(CContact), _P(CContact), _P(CSeam)]),
    "sc_tool_plane_compute": (_status_t, [_P(CContact), _P(CContact), _P(CSeam), _dp, _P(CToolPlane)]),
    "sc_two_point_compute": (_status_t, [_P(CContact), _P(CTwoPoint)]),
    "sc_two_point_distances": (_status_t, [_P(CTwoPoint), _dp, _dp, _P(CDistances)]),
    "sc_three_point_compute": (_status_t, [_P(CContact), ctypes.c_uint, _P(CThreePoint)]),
    "sc_three_point_distances": (_status_t, [_P(CThreePoint), _P(CDistances)]),
    "sc_metric_default": (_status_t, [_P(CContact), ctypes.c_uint, _P(CMetric)]),
    "sc_general_compute": (_status_t, [_P(CContact), ctypes.c_uint, _P(CMetric), _P(CGeneral)]),
    "sc_basis_rank": (_status_t, [_P(CBasis), _P(CMetric), _P(ctypes.c_uint)]),
    "sc_basis_same_span": (_status_t, [_P(CBasis), _P(CBasis), _P(CMetric), _real, _P(ctypes.c_int)]),
    "sc_motion_global": (_status_t, [_P(CBasis), _dp, _dp]),
    "sc_motion_local": (_status_t, [_P(CBasis), _P(CLocalSpec), _P(CMetric), _dp, _dp]),
    "sc_motion_project": (_status_t, [_P(CBasis), _P(CMetric), _dp, _dp, _dp]),
    "sc_motion_from_distance_rates": (_status_t, [_P(CDistances), _dp, _dp]),
    "sc_force_identify": (_status_t, [_P(CBasis), _P(CMetric), _dp, _dp, _dp]),
    "sc_twist_to_parent": (None, [_P(CFrame), _dp, _dp]),
    "sc_twist_to_child": (None, [_P(CFrame), _dp, _dp]),
    "sc_wrench_to_parent": (None, [_P(CFrame), _dp, _dp]),
    "sc_wrench_to_child": (None, [_P(CFrame), _dp, _dp]),
    "sc_contact_frame": (_status_t, [_P(CContact), _dp, _P(CFrame)]),
    "sc_arm_ur5e": (None, [_P(CArm)]),
    "sc_kin_fk": (_status_t, [_P(CArm), _dp, _P(CFrame), ctypes.c_void_p]),
    "sc_kin_jacobian": (_status_t, [_P(CArm), _dp, _P(CBasis)]),
}


class _Library:
    """The loaded core with prototypes set; a routine the library lacks raises
    LibraryError when called (so a partial build still serves the rest)."""

    def __init__(self, path: Path) -> None:
        if not path.is_file():
            how = ("SEAMCTL_LIB points to a missing file" if os.environ.get("SEAMCTL_LIB")
                   else "the core library has not been built")
            raise LibraryError(
                f"seamctl: cannot find the core library {path} ({how}); build it with "
                "`make build/lib/libseamctl.so` (or plain `make`) in the repository root, "
                "or set SEAMCTL_LIB to the path of a double-precision libseamctl.so")
        try:
            self.dll = ctypes.CDLL(str(path))
        except OSError as exc:
            raise LibraryError(f"seamctl: cannot load the core library {path}: {exc}; "
                               "rebuild it with `make build/lib/libseamctl.so`") from exc
        self.path = path
        self.missing: list[str] = []
        for name, (restype, argtypes) in _SIGNATURES.items():
            try:
                fn = getattr(self.dll, name)
            except AttributeError:
                self.missing.append(name)
                continue
            fn.restype = restype
            fn.argtypes = argtypes
            setattr(self, name, fn)
        if "sc_real_is_float" in self.missing:
            raise LibraryError(f"seamctl: {path} is not a seamctl core library (no sc_real_is_float)")
        if self.sc_real_is_float() != 0:
            raise LibraryError(
                f"seamctl: {path} was built with float as sc_real (-DSC_REAL_FLOAT); the Python "
                "tools need the double-precision build, `make build/lib/libseamctl.so`")

    def __getattr__(self, name: str) -> Any:
        # Only reached for names not set in __init__, i.e. missing routines.
        if name.startswith("sc_"):
            raise LibraryError(f"seamctl: the core library {self.__dict__.get('path')} lacks {name}; "
                               "rebuild it with `make build/lib/libseamctl.so`")
        raise AttributeError(name)


_LIB: _Library | None = None


def load_library() -> _Library:
    """Load (once) and return the core library; raises LibraryError."""
    global _LIB
    if _LIB is None:
        _LIB = _Library(library_path())
    return _LIB


def real_is_float() -> bool:
    """Whether the loaded core uses float (never true: such a library is refused)."""
    return bool(load_library().sc_real_is_float())


def status_name(code: int) -> str:
    """The core's name of a status code (``"SC_ERR_UNKNOWN"`` outside the enum)."""
    raw = load_library().sc_status_name(int(code))
    return raw.decode("ascii") if raw is not None else "SC_ERR_UNKNOWN"


# ---- Python-side values ------------------------------------------------------------


def _number(x: Any, name: str) -> float:
    if isinstance(x, bool) or not isinstance(x, numbers.Real):
        raise TypeError(f"{name}: expected a number, got {type(x).__name__}")
    try:
        return float(x)
    except OverflowError:       # an integer beyond the double range
        return (math.inf if x > 0 else -math.inf)


def _vector(x: Any, n: int, name: str) -> list[float]:
    if isinstance(x, (str, bytes, Mapping)) or not isinstance(x, Iterable):
        raise TypeError(f"{name}: expected {n} numbers, got {type(x).__name__}")
    seq = list(x)
    if len(seq) != n:
        raise ValueError(f"{name}: expected {n} numbers, got {len(seq)}")
    return [_number(v, f"{name}[{i}]") for i, v in enumerate(seq)]


def _c_vec(values: Sequence[float]) -> Any:
    return (_real * len(values))(*values)


def _list(arr: Any, n: int | None = None) -> list[float]:
    return [float(arr[i]) for i in range(len(arr) if n is None else n)]


@dataclass(frozen=True)
class Contact:
    """A vertex-surface contact: point (m) and outward unit normal."""
    point: tuple[float, float, float]
    normal: tuple[float, float, float]

    @classmethod
    def of(cls, value: Any, name: str = "contact") -> Contact:
        """A Contact from a Contact, a mapping {"point", "normal"} or a pair (point, normal)."""
        if isinstance(value, Contact):
            return value
        if isinstance(value, CContact):
            return cls(tuple(value.point), tuple(value.normal))  # type: ignore[arg-type]
        if isinstance(value, Mapping):
            for key in ("point", "normal"):
                if key not in value:
                    raise ValueError(f"{name}.{key}: missing")
            point, normal = value["point"], value["normal"]
        else:
            if isinstance(value, (str, bytes)) or not isinstance(value, Iterable):
                raise TypeError(f"{name}: expected a contact (point, normal), got {type(value).__name__}")
            pair = list(value)
            if len(pair) != 2:
                raise ValueError(f"{name}: expected a contact (point, normal), got {len(pair)} items")
            point, normal = pair
        return cls(tuple(_vector(point, 3, f"{name}.point")),  # type: ignore[arg-type]
                   tuple(_vector(normal, 3, f"{name}.normal")))

    def to_c(self) -> CContact:
        return CContact(_Vec3(*self.point), _Vec3(*self.normal))


def _contacts(values: Any, name: str = "contacts") -> list[Contact]:
    if isinstance(values, (str, bytes, Mapping)) or not isinstance(values, Iterable):
        raise TypeError(f"{name}: expected a sequence of contacts, got {type(values).__name__}")
    return [Contact.of(v, f"{name}[{i}]") for i, v in enumerate(values)]


def _c_contacts(contacts: Sequence[Contact]) -> Any:
    arr = (CContact * max(1, len(contacts)))()
    for i, c in enumerate(contacts):
        arr[i] = c.to_c()
    return arr


@dataclass(frozen=True)
class Frame:
    """Pose of a frame A in B: rot[r][c] is component r of A's axis c; origin in B (m)."""
    rot: tuple[tuple[float, float, float], ...]
    origin: tuple[float, float, float]

    @classmethod
    def of(cls, value: Any, name: str = "frame") -> Frame:
        """A Frame from a Frame, a CFrame, a mapping {"rot", "origin"} or a pair (rot, origin)."""
        if isinstance(value, Frame):
            return value
        if isinstance(value, CFrame):
            return cls.from_c(value)
        if isinstance(value, Mapping):
            rot, origin = value.get("rot"), value.get("origin")
        else:
            pair = list(value) if isinstance(value, Iterable) else []
            if len(pair) != 2:
                raise ValueError(f"{name}: expected a frame (rot, origin)")
            rot, origin = pair
        if isinstance(rot, (str, bytes)) or not isinstance(rot, Iterable):
            raise TypeError(f"{name}.rot: expected 3 rows of 3 numbers")
        rows = list(rot)
        if len(rows) != 3:
            raise ValueError(f"{name}.rot: expected 3 rows, got {len(rows)}")
        return cls(tuple(tuple(_vector(r, 3, f"{name}.rot[{i}]")) for i, r in enumerate(rows)),
                   tuple(_vector(origin, 3, f"{name}.origin")))  # type: ignore[arg-type]

    @classmethod
    def from_c(cls, c: CFrame) -> Frame:
        return cls(tuple(tuple(float(c.rot[r][k]) for k in range(3)) for r in range(3)),
                   tuple(_list(c.origin)))  # type: ignore[arg-type]

    def to_c(self) -> CFrame:
        f = CFrame()
        for r in range(3):
            for k in range(3):
                f.rot[r][k] = self.rot[r][k]
            f.origin[r] = self.origin[r]
        return f

    def axis(self, c: int) -> list[float]:
        """Axis c (0 = X, 1 = Y, 2 = Z) of the frame, in the parent frame."""
        return [self.rot[r][c] for r in range(3)]


@dataclass(frozen=True)
class Metric:
    """sc_metric: characteristic length (m) and reference point."""
    length_m: float = DEFAULT_LENGTH_M
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @classmethod
    def of(cls, value: Any, name: str = "metric") -> Metric:
        if isinstance(value, Metric):
            return value
        if isinstance(value, CMetric):
            return cls(float(value.length_m), tuple(_list(value.origin)))  # type: ignore[arg-type]
        if isinstance(value, Mapping):
            return cls(_number(value.get("length_m"), f"{name}.length_m"),
                       tuple(_vector(value.get("origin"), 3, f"{name}.origin")))  # type: ignore[arg-type]
        length, origin = value
        return cls(_number(length, f"{name}.length_m"),
                   tuple(_vector(origin, 3, f"{name}.origin")))  # type: ignore[arg-type]

    def to_c(self) -> CMetric:
        return CMetric(self.length_m, _Vec3(*self.origin))


def _c_metric(metric: Any, allow_null: bool) -> Any:
    """A pointer argument for a metric; None means NULL where the core allows
    it (each routine documents what NULL means), else the metric
    SC_DEFAULT_LENGTH_M about the origin."""
    if metric is None:
        return None if allow_null else ctypes.byref(Metric().to_c())
    return ctypes.byref(Metric.of(metric).to_c())


def _basis_rows(cb: CBasis) -> list[list[float]]:
    return [_list(cb.col[c]) for c in range(min(int(cb.n), MAX_DOF))]


def _c_basis(basis: Any, name: str = "basis") -> CBasis:
    """A CBasis from a sequence of 0..6 screws (or a CBasis, passed as is)."""
    if isinstance(basis, CBasis):
        return basis
    if isinstance(basis, (str, bytes, Mapping)) or not isinstance(basis, Iterable):
        raise TypeError(f"{name}: expected a sequence of screws (6 numbers each)")
    cols = list(basis)
    if len(cols) > MAX_DOF:
        raise ValueError(f"{name}: expected at most {MAX_DOF} screws, got {len(cols)}")
    cb = CBasis()
    cb.n = len(cols)
    for c, col in enumerate(cols):
        cb.col[c] = _Vec6(*_vector(col, 6, f"{name}[{c}]"))
    return cb


def reals(obj: Any) -> Iterator[float]:
    """Every floating-point number inside a ctypes struct or array (recursively),
    e.g. to check that a core output is finite or all zero."""
    if isinstance(obj, ctypes.Structure):
        for fname, _ in obj._fields_:
            yield from reals(getattr(obj, fname))
    elif isinstance(obj, ctypes.Array):
        for item in obj:
            yield from reals(item)
    elif isinstance(obj, float):
        yield obj


# ---- results ------------------------------------------------------------------------

def _raw_field() -> Any:
    return field(default=None, repr=False, compare=False)


@dataclass
class _Status:
    status: str

    @property
    def ok(self) -> bool:
        return self.status == "SC_OK"


@dataclass
class SeamResult(_Status):
    """sc_seam_compute(): seam geometry, input frame."""
    sigma_rad: float
    axis: list[float]
    pd1: list[float]
    pd2: list[float]
    d1_m: float
    d2_m: float
    p_par: list[float]
    sin_sigma: float
    cos_sigma: float
    frame1: Frame
    frame2: Frame
    raw: CSeam = _raw_field()

    @classmethod
    def from_c(cls, status: str, s: CSeam) -> SeamResult:
        return cls(status, float(s.sigma_rad), _list(s.axis), _list(s.pd1), _list(s.pd2),
                   float(s.d1_m), float(s.d2_m), _list(s.p_par), float(s.sin_sigma),
                   float(s.cos_sigma), Frame.from_c(s.frame1), Frame.from_c(s.frame2), raw=s)


@dataclass
class ToolPlaneResult(_Status):
    """sc_tool_plane_compute()."""
    normal: list[float]
    tilt_rad: float
    asymmetry_m: float
    raw: CToolPlane = _raw_field()


@dataclass
class TwoPointResult(_Status):
    """sc_two_point_compute(): J = [Roll Pitch Yaw Slide], G, Slip."""
    contacts: list[Contact]
    seam: SeamResult
    twist_par: list[list[float]]
    twist: list[list[float]]
    wrench_par: list[list[float]]
    wrench: list[list[float]]
    slip: list[float]
    slip_par: list[float]
    slip_coords: list[float]
    raw: CTwoPoint = _raw_field()


@dataclass
class ThreePointResult(_Status):
    """sc_three_point_compute(): J = [Slide_ij Slide_ik Rot_i], G, pairwise seams."""
    contacts: list[Contact]
    i: int
    j: int
    k: int
    seams: list[SeamResult]       # pairs (0,1), (0,2), (1,2); each with its own status
    roll_point: list[list[float]]
    roll_axis: list[list[float]]
    screw_pitch_m: list[float]
    rot_axis: list[float]
    twist: list[list[float]]
    wrench: list[list[float]]
    raw: CThreePoint = _raw_field()


@dataclass
class GeneralResult(_Status):
    """sc_general_compute(): twist space, wrench basis, normal twists."""
    n_contacts: int
    contacts: list[Contact]
    metric: Metric
    twist: list[list[float]]
    wrench: list[list[float]]
    normal_twist: list[list[float]]
    raw: CGeneral = _raw_field()


@dataclass
class DistancesResult(_Status):
    """sc_distances: values (m) and rates rate[r][c] per unit basis rate c."""
    n: int
    value: list[float]
    rate: list[list[float]]
    raw: CDistances = _raw_field()


@dataclass
class MetricResult(_Status):
    metric: Metric


@dataclass
class RankResult(_Status):
    rank: int


@dataclass
class SpanResult(_Status):
    same: bool


@dataclass
class TwistResult(_Status):
    """A twist (input frame) and, where the routine gives them, its coordinates."""
    twist: list[float]
    qdot: list[float]


@dataclass
class QdotResult(_Status):
    qdot: list[float]


@dataclass
class ForceResult(_Status):
    """Contact forces (N, > 0 compressive) and the metric residual (N)."""
    force_n: list[float]
    residual_n: float


@dataclass
class FrameResult(_Status):
    frame: Frame


@dataclass
class KinematicsResult(_Status):
    """The flange pose in the base and the geometric Jacobian: jacobian[i] is
    the unit twist ``[w; v]`` of joint i (v at the base origin)."""
    flange: Frame
    jacobian: list[list[float]]


# ---- wrapped routines -----------------------------------------------------------------


def seam_compute(c1: Any, c2: Any) -> SeamResult:
    """sc_seam_compute(): seam geometry of two contacts."""
    a, b = Contact.of(c1, "c1").to_c(), Contact.of(c2, "c2").to_c()
    out = CSeam()
    st = load_library().sc_seam_compute(ctypes.byref(a), ctypes.byref(b), ctypes.byref(out))
    return SeamResult.from_c(status_name(st), out)


def tool_plane_compute(c1: Any, c2: Any, tool_point: Any, seam: SeamResult | CSeam | None = None) -> ToolPlaneResult:
    """sc_tool_plane_compute(); computes the seam of c1, c2 first unless given
    (and then answers that seam's status, with zeros, if the seam fails)."""
    a, b = Contact.of(c1, "c1").to_c(), Contact.of(c2, "c2").to_c()
    pt = _c_vec(_vector(tool_point, 3, "tool_point"))
    if seam is None:
        seam = seam_compute(c1, c2)
        if not seam.ok:
            return ToolPlaneResult(seam.status, [0.0] * 3, 0.0, 0.0, raw=CToolPlane())
    cs = seam.raw if isinstance(seam, SeamResult) else seam
    if not isinstance(cs, CSeam):
        raise TypeError("seam: expected a SeamResult or CSeam")
    out = CToolPlane()
    st = load_library().sc_tool_plane_compute(ctypes.byref(a), ctypes.byref(b), ctypes.byref(cs),
                                              pt, ctypes.byref(out))
    return ToolPlaneResult(status_name(st), _list(out.normal), float(out.tilt_rad),
                           float(out.asymmetry_m), raw=out)


def two_point_compute(contacts: Any) -> TwoPointResult:
    """sc_two_point_compute() of exactly two contacts."""
    cs = _contacts(contacts)
    if len(cs) != 2:
        raise ValueError(f"contacts: expected 2 contacts, got {len(cs)}")
    out = CTwoPoint()
    st = load_library().sc_two_point_compute(_c_contacts(cs), ctypes.byref(out))
    name = status_name(st)
    return TwoPointResult(
        name, cs, SeamResult.from_c(name, out.seam),
        _basis_rows(out.twist_par), _basis_rows(out.twist),
        _basis_rows(out.wrench_par), _basis_rows(out.wrench),
        _list(out.slip), _list(out.slip_par), _list(out.slip_coords), raw=out)


def three_point_compute(contacts: Any, base_i: int = 0) -> ThreePointResult:
    """sc_three_point_compute() of exactly three contacts with base contact base_i
    (passed to the core as is, so base_i > 2 gives SC_ERR_BAD_INDEX)."""
    cs = _contacts(contacts)
    if len(cs) != 3:
        raise ValueError(f"contacts: expected 3 contacts, got {len(cs)}")
    if isinstance(base_i, bool) or not isinstance(base_i, numbers.Integral) or not 0 <= base_i < 2**32:
        raise ValueError(f"base_i: expected an unsigned integer, got {base_i!r}")
    out = CThreePoint()
    st = load_library().sc_three_point_compute(_c_contacts(cs), int(base_i), ctypes.byref(out))
    seams = [SeamResult.from_c(status_name(out.seam_status[p]), out.seam[p]) for p in range(3)]
    return ThreePointResult(
        status_name(st), cs, int(out.i), int(out.j), int(out.k), seams,
        [_list(out.roll_point[q]) for q in range(2)], [_list(out.roll_axis[q]) for q in range(2)],
        _list(out.screw_pitch_m), _list(out.rot_axis),
        _basis_rows(out.twist), _basis_rows(out.wrench), raw=out)


def metric_default(contacts: Any) -> MetricResult:
    """sc_metric_default(): SC_DEFAULT_LENGTH_M about the centroid of the points."""
    cs = _contacts(contacts)
    out = CMetric()
    st = load_library().sc_metric_default(_c_contacts(cs), len(cs), ctypes.byref(out))
    return MetricResult(status_name(st), Metric.of(out))


def general_compute(contacts: Any, metric: Any = None) -> GeneralResult:
    """sc_general_compute() of 0.. contacts (more than 5 reach the core, which
    answers SC_ERR_BAD_COUNT). metric None: the core's default metric."""
    cs = _contacts(contacts)
    out = CGeneral()
    st = load_library().sc_general_compute(_c_contacts(cs), len(cs), _c_metric(metric, True),
                                           ctypes.byref(out))
    n = min(int(out.n_contacts), MAX_CONTACTS)
    return GeneralResult(
        status_name(st), int(out.n_contacts), [Contact.of(out.contact[i]) for i in range(n)],
        Metric.of(out.metric), _basis_rows(out.twist), _basis_rows(out.wrench),
        _basis_rows(out.normal_twist), raw=out)


def basis_rank(basis: Any, metric: Any = None) -> RankResult:
    """sc_basis_rank(); metric None = NULL (1 m about the origin)."""
    cb = _c_basis(basis)
    rank = ctypes.c_uint(0)
    st = load_library().sc_basis_rank(ctypes.byref(cb), _c_metric(metric, True), ctypes.byref(rank))
    return RankResult(status_name(st), int(rank.value))


def basis_same_span(a: Any, b: Any, metric: Any = None, rel_tol: float = 0.0) -> SpanResult:
    """sc_basis_same_span(); rel_tol <= 0 selects the core's default."""
    ca, cb = _c_basis(a, "a"), _c_basis(b, "b")
    same = ctypes.c_int(0)
    st = load_library().sc_basis_same_span(ctypes.byref(ca), ctypes.byref(cb), _c_metric(metric, True),
                                           _number(rel_tol, "rel_tol"), ctypes.byref(same))
    return SpanResult(status_name(st), bool(same.value))


def motion_global(basis: Any, qdot: Any) -> TwistResult:
    """sc_motion_global(): twist = sum_c qdot[c] basis[c]; the result's qdot
    echoes the input coordinates."""
    cb = _c_basis(basis)
    q = _vector(qdot, min(int(cb.n), MAX_DOF), "qdot")
    qa = (_real * MAX_DOF)(*q[:MAX_DOF])
    tw = _Vec6()
    st = load_library().sc_motion_global(ctypes.byref(cb), qa, tw)
    return TwistResult(status_name(st), _list(tw), q)


@dataclass
class SetPoints:
    """Local set-points of one contact: its task frame (pose in the input frame)
    and the specified components, a mapping from "wx" "wy" "wz" "vx" "vy" "vz"
    to values (rad/s, m/s) along the task-frame axes; the rest are don't-cares."""
    frame: Any
    values: Mapping[str, float]

    COMPONENTS = ("wx", "wy", "wz", "vx", "vy", "vz")


def _c_local_spec(spec: Sequence[SetPoints] | CLocalSpec) -> CLocalSpec:
    if isinstance(spec, CLocalSpec):
        return spec
    items = list(spec)
    if len(items) > MAX_CONTACTS:
        raise ValueError(f"spec: expected at most {MAX_CONTACTS} task frames, got {len(items)}")
    cs = CLocalSpec()
    cs.n_contacts = len(items)
    for c, sp in enumerate(items):
        cs.task_frame[c] = Frame.of(sp.frame, f"spec[{c}].frame").to_c()
        mask = 0
        for key, val in sp.values.items():
            if key not in SetPoints.COMPONENTS:
                raise ValueError(f"spec[{c}].values: unknown component {key!r} "
                                 f"(expected one of {', '.join(SetPoints.COMPONENTS)})")
            b = SetPoints.COMPONENTS.index(key)
            mask |= 1 << b
            cs.value[c][b] = _number(val, f"spec[{c}].values[{key!r}]")
        cs.mask[c] = mask
    return cs


def motion_local(basis: Any, spec: Sequence[SetPoints] | CLocalSpec, metric: Any = None) -> TwistResult:
    """sc_motion_local(): the least-norm compatible twist meeting the set-points.
    metric None: SC_DEFAULT_LENGTH_M about the input origin (the core's NULL)."""
    cb, cs = _c_basis(basis), _c_local_spec(spec)
    tw, q = _Vec6(), (_real * MAX_DOF)()
    st = load_library().sc_motion_local(ctypes.byref(cb), ctypes.byref(cs), _c_metric(metric, True), tw, q)
    return TwistResult(status_name(st), _list(tw), _list(q, min(int(cb.n), MAX_DOF)))


def motion_project(basis: Any, desired: Any, metric: Any = None) -> TwistResult:
    """sc_motion_project(): the compatible twist closest to `desired` in the metric.
    metric None: SC_DEFAULT_LENGTH_M about the input origin (the core's NULL)."""
    cb = _c_basis(basis)
    d = _c_vec(_vector(desired, 6, "desired"))
    tw, q = _Vec6(), (_real * MAX_DOF)()
    st = load_library().sc_motion_project(ctypes.byref(cb), _c_metric(metric, True), d, tw, q)
    return TwistResult(status_name(st), _list(tw), _list(q, min(int(cb.n), MAX_DOF)))


def _distances(st: int, out: CDistances) -> DistancesResult:
    n = min(int(out.n), 4)
    return DistancesResult(status_name(st), int(out.n), _list(out.value, n),
                           [_list(out.rate[r], n) for r in range(n)], raw=out)


def two_point_distances(model: TwoPointResult | CTwoPoint, tool_point: Any,
                        seam_ref: Any = (0.0, 0.0, 0.0)) -> DistancesResult:
    """sc_two_point_distances(): d1 (signed), tool z, p2 x, position along the seam."""
    raw = model.raw if isinstance(model, TwoPointResult) else model
    if not isinstance(raw, CTwoPoint):
        raise TypeError("model: expected a TwoPointResult or CTwoPoint")
    pt = _c_vec(_vector(tool_point, 3, "tool_point"))
    ref = _c_vec(_vector(seam_ref, 3, "seam_ref"))
    out = CDistances()
    st = load_library().sc_two_point_distances(ctypes.byref(raw), pt, ref, ctypes.byref(out))
    return _distances(st, out)


def three_point_distances(model: ThreePointResult | CThreePoint) -> DistancesResult:
    """sc_three_point_distances()."""
    raw = model.raw if isinstance(model, ThreePointResult) else model
    if not isinstance(raw, CThreePoint):
        raise TypeError("model: expected a ThreePointResult or CThreePoint")
    out = CDistances()
    st = load_library().sc_three_point_distances(ctypes.byref(raw), ctypes.byref(out))
    return _distances(st, out)


def motion_from_distance_rates(dist: DistancesResult | CDistances, ddot: Any) -> QdotResult:
    """sc_motion_from_distance_rates(): solve rate * qdot = ddot."""
    raw = dist.raw if isinstance(dist, DistancesResult) else dist
    if not isinstance(raw, CDistances):
        raise TypeError("dist: expected a DistancesResult or CDistances")
    n = min(int(raw.n), 4)
    dd = (_real * 4)(*_vector(ddot, n, "ddot"))
    q = (_real * 4)()
    st = load_library().sc_motion_from_distance_rates(ctypes.byref(raw), dd, q)
    return QdotResult(status_name(st), _list(q, n))


def force_identify(wrench_basis: Any, wrench: Any, metric: Any = None) -> ForceResult:
    """sc_force_identify(): least-squares contact forces of a measured wrench.
    metric None: SC_DEFAULT_LENGTH_M about the input origin (the core's NULL)."""
    cb = _c_basis(wrench_basis, "wrench_basis")
    w = _c_vec(_vector(wrench, 6, "wrench"))
    f, res = (_real * MAX_DOF)(), _real(0.0)
    st = load_library().sc_force_identify(ctypes.byref(cb), _c_metric(metric, True), w, f, ctypes.byref(res))
    return ForceResult(status_name(st), _list(f, min(int(cb.n), MAX_DOF)), float(res.value))


def _screw_map(fname: str, frame: Any, screw: Any) -> list[float]:
    cf = Frame.of(frame).to_c()
    src = _c_vec(_vector(screw, 6, "screw"))
    dst = _Vec6()
    getattr(load_library(), fname)(ctypes.byref(cf), src, dst)
    return _list(dst)


def twist_to_parent(a_in_b: Any, twist_a: Any) -> list[float]:
    """sc_twist_to_parent(): a twist given in frame A, expressed in B."""
    return _screw_map("sc_twist_to_parent", a_in_b, twist_a)


def twist_to_child(a_in_b: Any, twist_b: Any) -> list[float]:
    """sc_twist_to_child(): a twist given in frame B, expressed in A."""
    return _screw_map("sc_twist_to_child", a_in_b, twist_b)


def wrench_to_parent(a_in_b: Any, wrench_a: Any) -> list[float]:
    """sc_wrench_to_parent(): a wrench given in frame A, expressed in B."""
    return _screw_map("sc_wrench_to_parent", a_in_b, wrench_a)


def wrench_to_child(a_in_b: Any, wrench_b: Any) -> list[float]:
    """sc_wrench_to_child(): a wrench given in frame B, expressed in A."""
    return _screw_map("sc_wrench_to_child", a_in_b, wrench_b)


def contact_frame(contact: Any, x_hint: Any = None) -> FrameResult:
    """sc_contact_frame(): Z = normal, X = x_hint in the tangent plane, origin = point."""
    cc = Contact.of(contact).to_c()
    hint = None if x_hint is None else _c_vec(_vector(x_hint, 3, "x_hint"))
    out = CFrame()
    st = load_library().sc_contact_frame(ctypes.byref(cc), hint, ctypes.byref(out))
    return FrameResult(status_name(st), Frame.from_c(out))


def ur5e_fk_jacobian(q: Any) -> KinematicsResult:
    """sc_kin_fk() and sc_kin_jacobian() of the UR5e-like arm of sc_arm_ur5e()
    (the arm of the controller and the simulator) at joint positions `q` (6
    numbers, rad)."""
    lib = load_library()
    arm = CArm()
    lib.sc_arm_ur5e(ctypes.byref(arm))
    qc = (_real * 6)(*_vector(q, 6, "q"))
    flange, jac = CFrame(), CBasis()
    st = lib.sc_kin_fk(ctypes.byref(arm), qc, ctypes.byref(flange), None)
    if st == 0:
        st = lib.sc_kin_jacobian(ctypes.byref(arm), qc, ctypes.byref(jac))
    return KinematicsResult(status_name(st), Frame.from_c(flange), [list(jac.col[i]) for i in range(jac.n)])
