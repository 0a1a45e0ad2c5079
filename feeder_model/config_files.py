"""Reading feeder parameter files (ROS 2 params files or flat YAML) and the shipped presets.

One file serves the core, the command line and the ROS node::

    feeder_model_node:          # or /** , or a namespaced node name ending in the node name
      ros__parameters:
        architecture: vertical
        base_mass: 39.0
        ...

A flat mapping of the same keys is accepted too. Node-only settings (:data:`NODE_SETTINGS`,
e.g. ``frame_id``) may appear in the file; the core ignores them.

Presets are the files shipped in ``config/`` (``bfv``, ``bft``); they resolve from a source
checkout, a pip install (``<prefix>/share/feeder_model/config``) and a colcon install
(``install/feeder_model/share/feeder_model/config``) alike.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Iterable, Mapping, Optional, Union

import yaml

from .errors import FeederConfigError
from .node_settings import NODE_SETTING_NAMES
from .parameters import FeederParameters, parameters_from_mapping

DEFAULT_NODE_NAME = "feeder_model_node"
PACKAGE_NAME = "feeder_model"

#: Keys a params file may carry for the ROS node that are not feeder parameters: the node's
#: own settings (declared and validated by the node) and ROS's standard ``use_sim_time``.
NODE_SETTINGS = NODE_SETTING_NAMES + ("use_sim_time",)

PathLike = Union[str, os.PathLike]


def preset_directories() -> list:
    """Directories searched for presets, most specific first.

    ``FEEDER_MODEL_CONFIG_DIR`` (if set), ``share/feeder_model/config`` under each prefix of
    ``AMENT_PREFIX_PATH`` (colcon / apt installs), then ``config`` or
    ``share/feeder_model/config`` above this package's own directory (a source checkout, a
    pip install into any prefix, a colcon install space).
    """
    candidates = []
    env_dir = os.environ.get("FEEDER_MODEL_CONFIG_DIR")
    if env_dir:
        candidates.append(Path(env_dir))
    for prefix in filter(None, os.environ.get("AMENT_PREFIX_PATH", "").split(os.pathsep)):
        candidates.append(Path(prefix) / "share" / PACKAGE_NAME / "config")
    here = Path(__file__).resolve().parent
    for ancestor in here.parents:
        candidates.append(ancestor / "config")
        candidates.append(ancestor / "share" / PACKAGE_NAME / "config")
    seen, found = set(), []
    for directory in candidates:
        if directory in seen:
            continue
        seen.add(directory)
        if (directory / "bfv.yaml").is_file():
            found.append(directory)
    return found


def preset_names() -> list:
    """Names of the presets that can be loaded (``bfv``, ``bft``, ...)."""
    names = set()
    for directory in preset_directories():
        names.update(p.stem for p in directory.glob("*.yaml"))
    return sorted(names)


def resolve_config(path_or_preset: PathLike) -> Path:
    """The file a CONFIG argument names: an existing path, or a preset name.

    Raises
    ------
    FeederConfigError
        If it is neither a file nor a known preset (a directory is an error too).
    """
    text = os.fspath(path_or_preset)
    path = Path(text)
    if path.is_dir():
        raise FeederConfigError(f"{text}: is a directory, not a parameter file")
    if path.is_file():
        return path
    looks_like_name = os.sep not in text and not text.endswith((".yaml", ".yml"))
    if looks_like_name:
        for directory in preset_directories():
            candidate = directory / f"{text}.yaml"
            if candidate.is_file():
                return candidate
        known = ", ".join(preset_names()) or "none found"
        raise FeederConfigError(f"{text}: no such file or preset (presets: {known})")
    raise FeederConfigError(f"{text}: no such file")


def read_yaml(path: Path) -> object:
    """Parse a YAML file, turning every failure into :class:`FeederConfigError`."""
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise FeederConfigError(f"{path}: cannot read: {exc}") from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise FeederConfigError(f"{path}: malformed YAML{where}: {problem}") from None


def _node_section(document: Mapping, node_name: str, source: str) -> Mapping:
    """The parameters for ``node_name`` from a ROS params document, or the flat mapping."""
    sections = {k: v for k, v in document.items()
                if isinstance(v, Mapping) and "ros__parameters" in v}
    if not sections:
        return document  # flat mapping of keys
    merged: dict = {}
    matched = False
    # ROS applies wildcards first, then the node's own entry: same precedence here.
    for key in sorted(sections, key=lambda k: 0 if "*" in str(k) else 1):
        name = str(key)
        if name in ("/**", "**") or name.rsplit("/", 1)[-1] == node_name:
            params = sections[key]["ros__parameters"]
            if not isinstance(params, Mapping):
                raise FeederConfigError(f"{source}: {name}.ros__parameters must be a mapping")
            merged.update(params)
            matched = True
    if not matched:
        found = ", ".join(str(k) for k in sections)
        raise FeederConfigError(f"{source}: no parameters for node '{node_name}' "
                                f"(the file has: {found})")
    return merged


def read_parameter_mapping(path: Path, node_name: str = DEFAULT_NODE_NAME) -> dict:
    """The raw feeder-parameter mapping in a params file (node settings removed)."""
    document = read_yaml(path)
    if document is None:
        raise FeederConfigError(f"{path}: the file is empty")
    if not isinstance(document, Mapping):
        raise FeederConfigError(f"{path}: expected a mapping of parameters, "
                                f"got {type(document).__name__}")
    section = _node_section(document, node_name, str(path))
    return {k: v for k, v in section.items() if k not in NODE_SETTINGS}


def load_parameters(path_or_preset: PathLike,
                    overrides: Optional[Mapping] = None,
                    node_name: str = DEFAULT_NODE_NAME) -> FeederParameters:
    """Load, override and validate a feeder parameter set.

    Parameters
    ----------
    path_or_preset : str or path
        A params file, or a preset name (``bfv``, ``bft``).
    overrides : Mapping, optional
        Values that replace the file's (e.g. from ``--set``).
    node_name : str
        Node whose section to read from a ROS params file.

    Raises
    ------
    FeederConfigError
        For a missing or unreadable file, malformed YAML, and any invalid parameter; the
        message names the file or the key.
    """
    path = resolve_config(path_or_preset)
    mapping = read_parameter_mapping(path, node_name)
    if overrides:
        mapping.update(overrides)
    try:
        return parameters_from_mapping(mapping)
    except FeederConfigError as exc:
        raise FeederConfigError(f"{path}: {exc}") from None


def parse_override(text: str) -> tuple:
    """Parse one ``KEY=VALUE`` override; VALUE is read as YAML (``4``, ``1.5e5``, ``[0.1, ...]``)."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise FeederConfigError(f"{text!r}: an override must be KEY=VALUE")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError:
        value = raw
    return key, value


def parse_overrides(items: Iterable[str]) -> dict:
    """Parse repeated ``KEY=VALUE`` overrides into a mapping."""
    return dict(parse_override(item) for item in items)
