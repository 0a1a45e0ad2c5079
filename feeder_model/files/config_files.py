"""Reading feeder parameter files (ROS 2 params files or flat YAML) and the shipped presets.

One file serves the core, the command line and the ROS node::

    /**/feeder_model_node:      # any ROS node-name pattern: /**, /line1/feeder_a/..., ...
      ros__parameters:
        architecture: vertical
        base_mass: 39.0
        ...

A flat mapping of the same keys is accepted too. The file is read as ROS reads it:

* scalars are typed by rcl's rules (:mod:`feeder_model.files.rcl_yaml`: ``35e4`` is a double,
  ``"35e4"`` a string);
* the parameters of a node are those of every section whose name matches the node's fully
  qualified name (``/**``, ``/**/name``, ``/ns/*`` wildcards as rclpy matches them), applied in
  the file's order, later sections winning (:func:`resolve_node_parameters`);
* node settings (:data:`NODE_SETTINGS`, e.g. ``frame_id``) and ROS's own parameters
  (:data:`ROS_OWN_PARAMETERS`, e.g. ``use_sim_time``) may appear; the core ignores them, and
  :func:`split_parameters` sorts a resolved mapping into its kinds for every front end.

Presets are the files shipped in ``config/`` (``bfv``, ``bft``); they resolve from a source
checkout, a pip install (``<prefix>/share/feeder_model/config``) and a colcon install
(``install/feeder_model/share/feeder_model/config``) alike.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Iterable, Mapping, Optional, Union

import yaml

from feeder_model.core.errors import FeederConfigError
from feeder_model.core.node_settings import NODE_SETTING_NAMES
from feeder_model.core.parameters import (SPECS_BY_NAME, FeederParameters, parameters_from_mapping,
                                          unknown_key_error, validate_value)
from feeder_model.files.rcl_yaml import load_yaml, rcl_scalar

DEFAULT_NODE_NAME = "feeder_model_node"
PACKAGE_NAME = "feeder_model"

#: Parameters that belong to ROS (rclpy declares or reads them on every node), not to the
#: feeder: a params file shared across a launch may set them for every node. A trailing
#: ``.*`` stands for every name with that prefix (``qos_overrides./topic.publisher.depth``).
ROS_OWN_PARAMETERS = ("use_sim_time", "start_type_description_service", "qos_overrides.*")

#: Keys a params file may carry for the ROS node that are not feeder parameters: the node's
#: own settings (declared and validated by the node) and ROS's standard ``use_sim_time``.
NODE_SETTINGS = NODE_SETTING_NAMES + ("use_sim_time",)

#: The ROS key of a node section's parameters.
PARAMS_KEY = "ros__parameters"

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
    for index, directory in enumerate(candidates):
        if directory in seen:
            continue
        seen.add(directory)
        # FEEDER_MODEL_CONFIG_DIR is searched whatever it holds; the guessed directories only
        # when they hold the shipped presets (a stray "config" directory is not ours).
        if (env_dir and index == 0 and directory.is_dir()) or (directory / "bfv.yaml").is_file():
            found.append(directory)
    return found


#: Shipped files that are examples for other nodes or several feeders, not feeder presets:
#: ``line_example`` (a line for ``feeder_line``), ``sim_example``, ``controller_example``. They
#: resolve by name like a preset, but are not listed as presets.
EXAMPLE_SUFFIX = "_example"


def preset_names() -> list:
    """Names of the feeder presets that can be loaded (``bfv``, ``bft``, ...)."""
    names = set()
    for directory in preset_directories():
        names.update(p.stem for p in directory.glob("*.yaml")
                     if not p.stem.endswith(EXAMPLE_SUFFIX))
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


def read_yaml(path: Path, nulls: bool = False) -> object:
    """Parse a YAML file as rcl reads it, turning every failure into :class:`FeederConfigError`.

    Plain scalars are typed by rcl's rules (:func:`feeder_model.files.rcl_yaml.rcl_scalar`), and a
    key given twice in one mapping is an error. With ``nulls``, plain ``null``/``~`` are
    ``None`` (the package's own data files); without, strings as for rcl (params files).
    """
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise FeederConfigError(f"{path}: cannot read: {exc}") from None
    try:
        return load_yaml(text, nulls)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise FeederConfigError(f"{path}: malformed YAML{where}: {problem}") from None


# --------------------------------------------------------------------------- node sections
@dataclass(frozen=True)
class NodeSection:
    """One node section of a ROS params file, as rcl's parser stores it.

    Attributes
    ----------
    name : str
        The node name as written, nested keys joined with ``/`` and a leading ``/`` added
        (``/line1/feeder_a/feeder_model_node``, ``/**``, ``/**/feeder_model_node``).
    parameters : Mapping
        Its ``ros__parameters``, nested mappings flattened to dotted names as rcl does
        (``qos_overrides: {/x: {publisher: {depth: 5}}}`` -> ``qos_overrides./x.publisher.depth``).
    """

    name: str
    parameters: Mapping

    @property
    def is_pattern(self) -> bool:
        """Whether the name has a wildcard (``*`` or ``**``) anywhere."""
        return "*" in self.name

    @property
    def names_a_node(self) -> bool:
        """Whether the last component names a node (``.../feeder_model_node``), as opposed to
        every node of a namespace (``/**``, ``/line1/*``)."""
        return "*" not in self.name.rsplit("/", 1)[-1]

    def matches(self, fully_qualified_node_name: str) -> bool:
        """Whether this section applies to the node, by rclpy's rule: ``/*`` matches one name
        component (``(/\\w+)``), ``/**`` any number of them, and the whole name must match."""
        pattern = self.name.replace("/*", r"(/\w+)")
        return re.fullmatch(pattern, fully_qualified_node_name, flags=re.ASCII) is not None


class DoubledSectionError(FeederConfigError):
    """One node's section written twice in a params file (with and without the leading
    ``/``, or flat and nested): rcl merges them silently, the later value winning."""


_NAME_COMPONENT = re.compile(r"\w+|\*|\*\*", re.ASCII)


def _flatten(parameters: Mapping, prefix: str, out: dict, source: str) -> None:
    for key, value in parameters.items():
        name = f"{prefix}{key}"
        if isinstance(value, Mapping):
            _flatten(value, f"{name}.", out, source)
        else:
            out[name] = value


def _check_node_name(name: str, source: str) -> None:
    components = name.split("/")[1:]
    if not components or not all(_NAME_COMPONENT.fullmatch(c) for c in components):
        raise FeederConfigError(f"{source}: {name!r}: not a valid ROS node name or pattern "
                                "(components are names, * or **)")


def _walk(mapping: Mapping, prefix: str, out: dict, source: str) -> None:
    for key, value in mapping.items():
        if not isinstance(value, Mapping):
            raise FeederConfigError(f"{source}: {prefix}{key}: expected a node section "
                                    f"(a mapping with {PARAMS_KEY}), got {value!r}")
        name = f"{prefix}{key}" if str(prefix).endswith("/") or not prefix else \
            f"{prefix}/{key}"
        if PARAMS_KEY in value:
            full = name if name.startswith("/") else f"/{name}"
            _check_node_name(full, source)
            params = value[PARAMS_KEY]
            if params is None:
                params = {}
            if not isinstance(params, Mapping):
                raise FeederConfigError(f"{source}: {name}.{PARAMS_KEY} must be a mapping")
            flat: dict = {}
            _flatten(params, "", flat, source)
            # One section per node: the same node written a second time, with or without
            # the leading "/" or nested instead of flat, would silently replace the first
            # one's values; refused like a literally repeated key.
            for written in out:
                if (written if written.startswith("/") else f"/{written}") == full:
                    raise DoubledSectionError(
                        f"{source}: {name!r}: the same node as the section {written!r}, "
                        "written a second time (spelled with/without the leading '/' or "
                        "nested/flat): write each node's section once")
            out[name] = flat
            others = {k: v for k, v in value.items() if k != PARAMS_KEY}
            if others:
                raise FeederConfigError(f"{source}: {name}: unexpected keys beside "
                                        f"{PARAMS_KEY}: {', '.join(map(str, others))}")
        else:
            _walk(value, name, out, source)


def is_ros_params_document(document: object) -> bool:
    """Whether a parsed document is a ROS params file (some mapping has ``ros__parameters``),
    as opposed to a flat mapping of parameter keys."""
    if not isinstance(document, Mapping):
        return False
    return any(isinstance(v, Mapping) and (PARAMS_KEY in v or is_ros_params_document(v))
               for v in document.values())


def node_sections(document: Mapping, source: str = "params file") -> tuple:
    """The node sections of a ROS params document, in rcl's order.

    Parameters
    ----------
    document : Mapping
        A parsed params file (:func:`read_yaml`).
    source : str
        The file, for error messages.

    Returns
    -------
    tuple of NodeSection
        One per distinct node name as written, at its first appearance; empty for a flat
        mapping of parameter keys.

    Raises
    ------
    FeederConfigError
        For a malformed section (not a mapping, an invalid node name).
    """
    if not is_ros_params_document(document):
        return ()
    found: dict = {}
    _walk(document, "", found, source)
    return tuple(NodeSection(name if name.startswith("/") else f"/{name}", params)
                 for name, params in found.items())


def defined_node_names(document: Mapping, source: str = "params file") -> tuple:
    """The nodes a params file names without wildcards (``/line1/feeder_a/feeder_model_node``),
    in file order: the nodes a front end could create from it, one per section."""
    names = []
    for section in node_sections(document, source):
        if not section.is_pattern and section.name not in names:
            names.append(section.name)
    return tuple(names)


def _resolve(document: Mapping, fully_qualified_node_name: str, source: str):
    """(values, keys set by sections naming the node, names of the sections applied)."""
    sections = node_sections(document, source)
    if not sections:  # a flat mapping: every key is the node's own
        values = dict(document)
        return values, frozenset(values), ()
    values: dict = {}
    own: set = set()
    applied = []
    for section in sections:
        if section.matches(fully_qualified_node_name):
            values.update(section.parameters)
            applied.append(section.name)
            if section.names_a_node:
                own.update(section.parameters)
    return values, frozenset(own), tuple(applied)


def resolve_node_parameters(document: Mapping, fully_qualified_node_name: str) -> dict:
    """The parameters a node of this name receives from a params document, as rclpy gives them.

    Every section whose name matches (:meth:`NodeSection.matches`) applies, in the file's
    order (rcl's order: each distinct section name at its first appearance), a later
    section's value replacing an earlier one. So ``/**/feeder_model_node`` *after*
    ``/line1/feeder_a/feeder_model_node`` wins over it, as in the node. A flat mapping (no
    ``ros__parameters``) applies as a whole.

    Parameters
    ----------
    document : Mapping
        A parsed params file (:func:`read_yaml`).
    fully_qualified_node_name : str
        The node's namespace and name, ``/line1/feeder_a/feeder_model_node``.

    Returns
    -------
    dict
        Parameter name -> value (every key, feeder or not; nested names dotted).
    """
    return _resolve(document, fully_qualified_node_name, "params file")[0]


def node_specific_keys(document: Mapping, fully_qualified_node_name: str) -> frozenset:
    """The keys of :func:`resolve_node_parameters` that a section naming the node sets
    (``/line1/feeder_a/feeder_model_node``, ``/**/feeder_model_node``), as opposed to sections
    for every node of a namespace (``/**``, ``/line1/*``)."""
    return _resolve(document, fully_qualified_node_name, "params file")[1]


def node_name_from_option(text: str, defined: Iterable[str] = (),
                          node_name: str = DEFAULT_NODE_NAME) -> str:
    """The fully qualified node name a ``--node`` option names.

    ``/line1/feeder_a/feeder_model_node`` (ends in the node name, or is a node the file names)
    is a node; anything else, such as ``/line1/feeder_b``, is a namespace, meaning that
    namespace's ``feeder_model_node``. A relative name is taken from the root namespace.
    """
    name = "/" + text.strip().strip("/")
    if name == "/":
        return f"/{node_name}"
    if name.rsplit("/", 1)[-1] == node_name or name in tuple(defined):
        return name
    return f"{name}/{node_name}"


def feeder_node_names(document: Mapping, source: str = "params file",
                      node_name: str = DEFAULT_NODE_NAME) -> tuple:
    """The feeder nodes a params file defines: sections without wildcards whose node is named
    ``node_name`` (``/line1/feeder_a/feeder_model_node``). More than one makes the file
    ambiguous for a single-feeder front end (the CLI), which then needs ``--node``."""
    return tuple(name for name in defined_node_names(document, source)
                 if name.rsplit("/", 1)[-1] == node_name)


def choose_node(document: Mapping, node: Optional[str], source: str,
                node_name: str = DEFAULT_NODE_NAME) -> str:
    """The fully qualified name of the feeder node to read from a params document.

    Parameters
    ----------
    document : Mapping
        A parsed params file.
    node : str or None
        A ``--node`` option (:func:`node_name_from_option`); None: the file's only feeder
        node, or ``/feeder_model_node`` if it names none (wildcard sections only).
    source : str
        The file, for error messages.

    Raises
    ------
    FeederConfigError
        If ``node`` is None and the file defines several feeder nodes (the message lists
        them), or if no section of the file applies to the node chosen.
    """
    sections = node_sections(document, source)
    if not sections:
        return node_name_from_option(node or "", (), node_name)
    if node is None:
        feeders = feeder_node_names(document, source, node_name)
        if len(feeders) > 1:
            raise FeederConfigError(f"{source}: defines {len(feeders)} feeder nodes "
                                    f"({', '.join(feeders)}): choose one with --node NAME")
        fqn = feeders[0] if feeders else f"/{node_name}"
    else:
        fqn = node_name_from_option(node, defined_node_names(document, source), node_name)
    named = [s.name for s in sections if s.names_a_node]
    if node is not None and named and not any(s.names_a_node and s.matches(fqn)
                                              for s in sections):
        # Only sections for every node apply: most likely a typo in --node.
        raise FeederConfigError(f"{source}: no section names node {fqn} (the file names: "
                                f"{', '.join(named)})")
    if not any(s.matches(fqn) for s in sections):
        hint = "" if node else "; choose one with --node NAME"
        raise FeederConfigError(f"{source}: no parameters for node {fqn} (the file has: "
                                f"{', '.join(s.name for s in sections)}{hint})")
    return fqn


# --------------------------------------------------------------------------- key kinds
def is_ros_own_parameter(name: str) -> bool:
    """Whether ``name`` is one of :data:`ROS_OWN_PARAMETERS` (``.*`` entries as prefixes)."""
    for entry in ROS_OWN_PARAMETERS:
        if entry.endswith(".*"):
            if name.startswith(entry[:-1]):
                return True
        elif name == entry:
            return True
    return False


@dataclass(frozen=True)
class ParameterSplit:
    """A node's resolved parameters sorted by who they belong to.

    Attributes
    ----------
    feeder : dict
        Feeder parameters (keys of :data:`~feeder_model.core.parameters.PARAMETER_SPECS`), raw.
    node_settings : dict
        The node's own settings (:data:`~feeder_model.core.node_settings.NODE_SETTING_NAMES`).
    ros : dict
        ROS's own parameters (:data:`ROS_OWN_PARAMETERS`), which the feeder ignores.
    unknown_from_wildcard : tuple of str
        Unknown keys that only sections for every node (``/**``, ``/ns/*``) set: meant for
        other nodes of a launch; warn, do not fail.
    unknown_from_own_section : tuple of str
        Unknown keys that a section naming this node sets: typos; an error.
    """

    feeder: dict
    node_settings: dict
    ros: dict
    unknown_from_wildcard: tuple
    unknown_from_own_section: tuple

    def raise_for_unknown(self) -> None:
        """Raise :class:`FeederConfigError` (with a did-you-mean hint) for the first unknown
        key of the node's own section; unknown wildcard keys pass."""
        if self.unknown_from_own_section:
            raise unknown_key_error(self.unknown_from_own_section[0])


def split_parameters(values: Mapping, own_keys: Optional[Iterable[str]] = None) -> ParameterSplit:
    """Sort a resolved parameter mapping into feeder keys, node settings, ROS's own keys and
    unknown keys (by origin).

    Parameters
    ----------
    values : Mapping
        :func:`resolve_node_parameters` of a node (or any flat mapping).
    own_keys : iterable of str, optional
        :func:`node_specific_keys` of the node; default: every key is the node's own (an
        unknown key is then always an error).
    """
    own = set(values) if own_keys is None else set(own_keys)
    feeder, settings, ros = {}, {}, {}
    wildcard_unknown, own_unknown = [], []
    for key, value in values.items():
        if key in SPECS_BY_NAME:
            feeder[key] = value
        elif key in NODE_SETTING_NAMES:
            settings[key] = value
        elif is_ros_own_parameter(str(key)):
            ros[key] = value
        elif key in own:
            own_unknown.append(key)
        else:
            wildcard_unknown.append(key)
    return ParameterSplit(feeder, settings, ros, tuple(wildcard_unknown), tuple(own_unknown))


def _quoted_number_check(feeder: Mapping, source: str) -> None:
    """A quoted number is a string for ROS: say so, instead of a bare "must be a number"."""
    for key, value in feeder.items():
        spec = SPECS_BY_NAME[key]
        if spec.kind in ("float", "int") and isinstance(value, str):
            if isinstance(rcl_scalar(value.strip()), (int, float)):
                raise FeederConfigError(
                    f"{source}: {key}={value!r}: a quoted number is a string for ROS (rcl), "
                    f"write it without quotes: {key}: {value.strip()}")


# --------------------------------------------------------------------------- loading
@dataclass(frozen=True)
class LoadedFile:
    """What a params file gives one feeder node (see :func:`read_node_parameters`).

    Attributes
    ----------
    path : pathlib.Path
        The file read.
    node : str
        The fully qualified node name resolved for.
    split : ParameterSplit
        Its parameters by kind.
    """

    path: Path
    node: str
    split: ParameterSplit


def read_node_parameters(path_or_preset: PathLike, node: Optional[str] = None) -> LoadedFile:
    """Read a params file (or preset) for one feeder node, as the node would receive it.

    Parameters
    ----------
    path_or_preset : str or path
        A params file, or a preset name.
    node : str, optional
        ``--node``: a fully qualified node name or a namespace (:func:`choose_node`).

    Raises
    ------
    FeederConfigError
        For an unreadable, malformed or ambiguous file, or an unknown key in the node's own
        section (did-you-mean hint). Unknown keys of wildcard sections do not raise: they are
        in ``split.unknown_from_wildcard`` for the caller to warn about.
    """
    path = resolve_config(path_or_preset)
    document = read_yaml(path)
    if document is None:
        raise FeederConfigError(f"{path}: the file is empty")
    if not isinstance(document, Mapping):
        raise FeederConfigError(f"{path}: expected a mapping of parameters, "
                                f"got {type(document).__name__}")
    fqn = choose_node(document, node, str(path))
    values, own, _ = _resolve(document, fqn, str(path))
    split = split_parameters(values, own)
    try:
        split.raise_for_unknown()
    except FeederConfigError as exc:
        raise FeederConfigError(f"{path}: {exc}") from None
    _quoted_number_check(split.feeder, str(path))
    return LoadedFile(path, fqn, split)


def read_parameter_mapping(path: Path, node: Optional[str] = None) -> dict:
    """The raw feeder-parameter mapping in a params file (node settings and ROS keys removed)."""
    return dict(read_node_parameters(path, node).split.feeder)


def parameters_from_file(loaded: LoadedFile, overrides: Optional[Mapping] = None,
                         overrides_source: str = "overrides") -> FeederParameters:
    """Validate :attr:`LoadedFile.split` ``.feeder`` with ``overrides`` applied.

    An error names its source: ``overrides_source`` (e.g. ``--set``) for a bad override
    (unknown key, bad value, or a cross-check failing on an overridden key), else the file.
    """
    mapping = dict(loaded.split.feeder)
    overrides = dict(overrides or {})
    for key, value in overrides.items():
        try:
            if key not in SPECS_BY_NAME:
                raise unknown_key_error(key)
            validate_value(key, value)
        except FeederConfigError as exc:
            raise FeederConfigError(f"{overrides_source} {exc}") from None
    mapping.update(overrides)
    try:
        return parameters_from_mapping(mapping)
    except FeederConfigError as exc:
        culprit = re.match(r"[A-Za-z_]\w*", str(exc))
        source = (overrides_source if culprit is not None and culprit.group() in overrides
                  else loaded.path)
        if source != loaded.path:
            raise FeederConfigError(f"{source} {exc}") from None
        given = "".join(f", {overrides_source} {k}={v!r}" for k, v in overrides.items())
        raise FeederConfigError(f"{loaded.path}: {exc}"
                                + (f" (with{given[1:]})" if given else "")) from None


def load_parameters(path_or_preset: PathLike,
                    overrides: Optional[Mapping] = None,
                    node: Optional[str] = None) -> FeederParameters:
    """Load, override and validate a feeder parameter set.

    Parameters
    ----------
    path_or_preset : str or path
        A params file, or a preset name (``bfv``, ``bft``).
    overrides : Mapping, optional
        Values that replace the file's (e.g. from ``--set``).
    node : str, optional
        Which node of a multi-node params file: a fully qualified node name
        (``/line1/feeder_a/feeder_model_node``) or a namespace (``/line1/feeder_a``); default
        the file's only feeder node. Sections apply as rclpy applies them to that node.

    Raises
    ------
    FeederConfigError
        For a missing or unreadable file, malformed YAML, a file with several feeder nodes
        and no ``node``, and any invalid parameter; the message names the file or the key.
        Unknown keys of sections for every node (``/**``) are ignored here.
    """
    return parameters_from_file(read_node_parameters(path_or_preset, node), overrides)


def parse_override(text: str) -> tuple:
    """Parse one ``KEY=VALUE`` override; VALUE is read as a params file value is, by rcl's
    rules (``4`` int, ``1.5e5`` float, ``[0.1, 0.2, 0.3]`` list, ``bfv`` string)."""
    key, sep, raw = text.partition("=")
    key = key.strip()
    if not sep or not key:
        raise FeederConfigError(f"{text!r}: an override must be KEY=VALUE")
    try:
        value = load_yaml(raw) if raw.strip() else None
    except yaml.YAMLError:
        value = raw
    return key, value


def parse_overrides(items: Iterable[str]) -> dict:
    """Parse repeated ``KEY=VALUE`` overrides into a mapping."""
    return dict(parse_override(item) for item in items)
