"""`Spec`: a parsed, checked spec, as the command line reads it from a TOML file."""

from __future__ import annotations

import os
from collections.abc import Mapping
from typing import Any, NamedTuple, Optional, Union

from . import _flapsweep, _toml
from ._flapsweep import RequestError

PathLike = Union[str, "os.PathLike[str]"]


class Axis(NamedTuple):
    """A swept parameter: its name, unit, meaning, values and (categorical) option names."""

    name: str
    unit: str
    long_name: str
    values: list
    choices: Optional[list]


class Spec:
    """A spec: what to evaluate (wing, fluid, kinematics, model, resolution, sampling).

    Make one with `Spec.load(path)`, `Spec.from_toml(text)`, `Spec.from_dict(d)` or
    `Spec.hover_map()`; change it with `spec.with_(key=value)`. `str(spec)` is its TOML.
    Every check the command line makes on a spec file is made here, with the same messages
    (`flapsweep.SpecError`).
    """

    __slots__ = ("_inner",)

    def __init__(self, inner: _flapsweep.Spec):
        self._inner = inner

    @classmethod
    def load(cls, path: PathLike) -> "Spec":
        """Reads a spec file; a relative `csv = …` resolves against the file's folder."""
        return cls(_flapsweep.Spec.load(os.fspath(path)))

    @classmethod
    def from_toml(cls, text: str, *, source: str = "<string>") -> "Spec":
        """Parses TOML text; a relative `csv = …` resolves against the working directory.
        `source` names the spec in error messages."""
        return cls(_flapsweep.Spec.parse(text, source, os.getcwd()))

    @classmethod
    def from_dict(cls, d: Mapping[str, Mapping[str, Any]], *, source: str = "<dict>") -> "Spec":
        """A spec from nested dicts, `{"wing": {"preset": "robofly"}, "kinematics": {…}}`: a
        value, a list, or a dict `{"from": …, "to": …, "steps": …}` is an axis, as in TOML."""
        return cls.from_toml(_toml.dumps(d), source=source)

    @classmethod
    def hover_map(cls) -> "Spec":
        """The built-in hover map (`examples/hover-map.toml`, 1,370,250 combinations)."""
        return cls(_flapsweep.Spec.hover_map())

    def with_(self, changes: Optional[Mapping[str, Any]] = None, /, **keys: Any) -> "Spec":
        """A copy with keys changed: `spec.with_(stroke_amplitude_deg={"from": 60, "to": 180,
        "steps": 25}, alpha_mid_deg=45)`. A key is a parameter or setting name (its section is
        found), or `"section.key"` in `changes` where a name is in several sections
        (`{"wing.preset": "mfi"}`) or is not a Python name (`"lift_coefficients[0]"`)."""
        edits = []
        for name, v in {**(changes or {}), **keys}.items():
            section, _, key = name.rpartition(".")
            if not section:
                found = _flapsweep.section_of(name)
                if found is None:
                    raise RequestError(
                        f"{name}: no spec key of that name in exactly one section "
                        "(`flapsweep params` lists them); give it as \"section.key\"")
                section, key = found, name
            edits.append((section, key, _toml.value(v)))
        return Spec(self._inner.with_changes(edits))

    @property
    def text(self) -> str:
        """The TOML text."""
        return self._inner.text

    @property
    def source(self) -> str:
        """Where the spec came from, as errors name it."""
        return self._inner.source

    @property
    def combinations(self) -> int:
        """How many combinations a sweep evaluates."""
        return self._inner.combinations

    @property
    def sampling(self) -> str:
        """`"grid"`, `"random"` or `"sobol"`."""
        return self._inner.sampling

    @property
    def axes(self) -> list[Axis]:
        """The swept parameters, in row order (the last varies fastest on a grid)."""
        return [Axis(*a) for a in self._inner.axes]

    def __str__(self) -> str:
        return self._inner.text

    def __repr__(self) -> str:
        return repr(self._inner)

    def __eq__(self, other: object) -> bool:
        return isinstance(other, Spec) and other.text == self.text

    def __hash__(self) -> int:
        return hash(self.text)

    def __reduce__(self):
        # Pickled as its text and folder (a Dask task carries the spec to its worker).
        return (_rebuild, (self.text, self.source, os.fspath(self._inner.dir)))


def _rebuild(text: str, source: str, folder: str) -> Spec:
    return Spec(_flapsweep.Spec.parse(text, source, folder))


def as_spec(spec: Union[Spec, PathLike]) -> Spec:
    """A `Spec`, or a spec file's path loaded."""
    return spec if isinstance(spec, Spec) else Spec.load(spec)
