"""What a sweep runs: a base configuration, axes of settings, seeds -> validated episodes.

A sweep file (TOML)::

    seeds = "0-29"              # "0-9,20,30-31", a list, or one number
    combine = "grid"            # every combination of the axes' values; "zip": the i-th of each
    config = "base.toml"        # optional: a configuration file (as for --config), the base
    cups = 3                    # optional base values of the episode settings below
    source = "ground_truth"
    [base]                      # optional: configuration fields over the base (as in --config)
    model.assemblies.tau = 0.99
    [axes]
    model.assemblies.tau = [0.95, 0.98, 0.99]
    retrieval_model = ["forward", "mcs"]

An axis is any configuration field by its dotted name (``seriate config`` lists them) or one of
the episode settings ``retrieval_model``, ``cups`` (``world.n_cups``), ``source``
(``camera.source``), ``rescramble``; ``demo.strategy`` is a configuration field. ``stage`` (a
base, or an axis ``stage = ["12m", "20m", "30m"]``) is a named developmental stage of
``seriate.stages.STAGES``: its configuration values and retrieval model, under the other axes. Every value of
every axis is checked against the field's range, and every parameter point's whole
configuration is validated, before any episode runs: a bad one raises ConfigError naming it.

Each episode gets a key: a hash of everything that shapes it (the configuration, the seed, the
retrieval model, rescramble and the code version). Episodes whose demonstration cannot differ
(the same world, caretaker, controller and camera settings and seed; the child's model,
retrieval and imitation settings, the retrieval model and rescramble may differ) share a
``demo_key`` and run as one task, so that the demonstration is computed once
(``tasks.real_episode``).
"""

from __future__ import annotations

import dataclasses
import hashlib
import itertools
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from ..configbase import load_toml, set_dotted, update, validate
from ..errors import ConfigError

MODELS = ("forward", "callback", "mcs")
COMBINE = ("grid", "zip")
SEED_MAX = 2**31 - 1
# episode settings that are not configuration fields, and configuration fields they stand for
ALIASES = {"cups": "world.n_cups", "source": "camera.source", "retrieval.model": "retrieval_model"}
SETTINGS = ("retrieval_model", "rescramble")  # shape an episode, passed to run_episode
# configuration sections that shape the demonstration and the frames the child sees of it (what
# it learns from them depends on "model" and "retrieval" too: tasks.real_episode learns again)
DEMO_SECTIONS = ("world", "demo", "control", "camera")
# sections that do not shape an episode at all
IDLE_SECTIONS = ("robota",)
TOP_KEYS = {"seeds", "combine", "config", "base", "axes", "stage", "cups", "source", "retrieval_model",
            "rescramble"}


@dataclass(frozen=True)
class Episode:
    """One episode of a sweep: its parameter point, seed and everything run_episode needs."""

    point: tuple  # ((axis, value), ...) in axis order
    seed: int
    model: str
    rescramble: bool
    config: Any  # seriate.config.Config with world.seed = seed
    key: str  # hash of everything that shapes the episode
    demo_key: str  # hash of everything that shapes its demonstration and the frames the child sees

    @property
    def label(self) -> str:
        return " ".join([*(f"{a}={v}" for a, v in self.point), f"seed {self.seed}"])


@dataclass
class Plan:
    axes: list[tuple[str, list]]  # (name, values) in order
    combine: str
    seeds: list[int]
    base: Any  # Config
    model: str  # the retrieval model when it is not an axis
    rescramble: bool
    points: list[tuple] = field(default_factory=list)
    episodes: list[Episode] = field(default_factory=list)
    code: str = ""

    @property
    def axis_names(self) -> list[str]:
        return [a for a, _ in self.axes]

    def describe(self) -> dict:
        """Plain data for sweep.json (what ``--report`` reads back)."""
        return {"axes": [[a, list(v)] for a, v in self.axes], "combine": self.combine,
                "seeds": self.seeds, "model": self.model, "rescramble": self.rescramble,
                "code version": self.code, "episodes": len(self.episodes),
                "base": self.base.to_dict()}


# ------------------------------------------------------------------------------------- parsing
def parse_seeds(text: Any, where: str = "seeds") -> list[int]:
    """"0-29", "0-9,20", [1, 2, 3] or 7 -> a list of distinct seeds in 0 .. 2**31 - 1."""
    out: list[int] = []
    if isinstance(text, bool):
        raise ConfigError(f"{where} = {text!r}: expected seeds such as \"0-29\" or [0, 1, 2]")
    if isinstance(text, int):
        items: list = [text]
    elif isinstance(text, (list, tuple)):
        items = list(text)
    elif isinstance(text, str):
        items = [p.strip() for p in text.split(",") if p.strip()]
    else:
        raise ConfigError(f"{where} = {text!r}: expected seeds such as \"0-29\" or [0, 1, 2]")
    for it in items:
        if isinstance(it, int) and not isinstance(it, bool):
            lo = hi = it
        elif isinstance(it, str):
            a, sep, b = it.partition("-")
            try:
                lo, hi = (int(a), int(b)) if sep else (int(a), int(a))
            except ValueError:
                raise ConfigError(f"{where}: {it!r} is not a seed or a range such as 0-29") from None
        else:
            raise ConfigError(f"{where}: {it!r} is not a seed or a range such as 0-29")
        if lo < 0 or hi > SEED_MAX or hi < lo:
            raise ConfigError(f"{where}: {it!r}: seeds must be 0 .. 2**31 - 1, low to high")
        if hi - lo > 10_000_000:
            raise ConfigError(f"{where}: {it!r} is more than ten million seeds")
        out += [s for s in range(lo, hi + 1)]
    seen: set[int] = set()
    uniq = [s for s in out if not (s in seen or seen.add(s))]
    if not uniq:
        raise ConfigError(f"{where} is empty: give seeds such as \"0-29\"")
    return uniq


def parse_value(text: str) -> Any:
    """A value from the command line: a whole number, a number, true/false, or text."""
    t = text.strip()
    low = t.lower()
    if low in ("true", "false"):
        return low == "true"
    for conv in (int, float):
        try:
            return conv(t)
        except ValueError:
            pass
    return t


def parse_param(text: str) -> tuple[str, list]:
    """``--param model.assemblies.tau=0.95,0.99`` -> ("model.assemblies.tau", [0.95, 0.99])."""
    name, sep, values = text.partition("=")
    name = name.strip()
    if not sep or not name:
        raise ConfigError(f"--param {text!r}: expected NAME=VALUE[,VALUE...], e.g. model.assemblies.tau=0.95,0.99")
    vals = [parse_value(v) for v in values.split(",") if v.strip()]
    return name, vals


def _flatten_axes(table: Mapping, prefix: str = "") -> list[tuple[str, Any]]:
    out = []
    for k, v in table.items():
        name = f"{prefix}{k}"
        if isinstance(v, Mapping):
            out += _flatten_axes(v, name + ".")
        else:
            out.append((name, v))
    return out


def read_sweep_file(path: str | Path) -> dict:
    """The sweep file as data (ConfigError for a missing file, bad TOML or an unknown key)."""
    p = Path(path)
    try:
        data = load_toml(p)
    except ConfigError as exc:
        raise ConfigError(str(exc).replace("configuration file", "sweep file", 1)) from None
    except UnicodeDecodeError:
        raise ConfigError(f"sweep file {str(p)!r} is not UTF-8 text") from None
    unknown = sorted(set(data) - TOP_KEYS)
    if unknown:
        raise ConfigError(f"sweep file {str(p)!r}: unknown key {unknown[0]!r}; known keys: "
                          f"{', '.join(sorted(TOP_KEYS))}")
    for k in ("base", "axes"):
        if k in data and not isinstance(data[k], Mapping):
            raise ConfigError(f"sweep file {str(p)!r}: {k} must be a table ([{k}])")
    data = dict(data)
    data["axes"] = _flatten_axes(data.get("axes", {}))
    if "config" in data:  # relative to the sweep file
        if not isinstance(data["config"], str):
            raise ConfigError(f"sweep file {str(p)!r}: config must be the path of a configuration file")
        data["config"] = str((p.parent / data["config"]) if not Path(data["config"]).is_absolute()
                             else Path(data["config"]))
    return data


# ---------------------------------------------------------------------------------- validation
def _canonical(name: str) -> str:
    return ALIASES.get(name, name)


def _apply(cfg, name: str, value: Any, where: str):
    """cfg with configuration field ``name`` set to ``value`` (ConfigError naming ``where``)."""
    if name == "world.seed":
        raise ConfigError(f"{where}: world.seed is set by the sweep's seeds, not an axis")
    try:
        return set_dotted(cfg, name, value)
    except ConfigError as exc:
        raise ConfigError(f"{where}: {exc}") from None


def _check_setting(name: str, value: Any, where: str) -> Any:
    if name == "retrieval_model":
        if value not in MODELS:
            raise ConfigError(f"{where}: retrieval_model = {value!r} is not allowed: one of "
                              f"{', '.join(repr(m) for m in MODELS)}")
    elif name == "rescramble":
        if not isinstance(value, bool):
            raise ConfigError(f"{where}: rescramble = {value!r}: expected true or false")
    return value


def stage_overrides(name: Any, where: str = "stage") -> dict:
    """The settings of a named developmental stage (``seriate.stages.STAGES``: its
    configuration values by dotted name, and its ``retrieval_model``); ConfigError naming the
    stage when there is no such stage."""
    try:
        from .. import stages  # named developmental presets (owned by the model's engineers)
    except ImportError:
        stages = None
    table = getattr(stages, "STAGES", None) if stages is not None else None
    if not table or not isinstance(name, str) or name not in table:
        known = f"; known stages: {', '.join(table)}" if table else \
            " (this version defines no developmental stages)"
        raise ConfigError(f"{where}: unknown stage {name!r}{known}")
    preset = table[name]
    over = getattr(preset, "overrides", preset)
    if not isinstance(over, Mapping):
        raise ConfigError(f"{where}: stage {name!r} is not a table of configuration settings")
    out = dict(_flatten_axes(over))
    model = getattr(preset, "retrieval_model", None)
    if model is not None:
        out["retrieval_model"] = model
    return out


def _with_stage(cfg, model: str, name: Any, where: str):
    """(cfg, retrieval model) with the stage's settings applied."""
    for k, v in stage_overrides(name, where).items():
        c = _canonical(k)
        if c == "retrieval_model":
            model = _check_setting(c, v, f"{where} {name!r}")
        else:
            cfg = _apply(cfg, c, v, f"{where} {name!r}")
    return cfg, model


def _digest(data: Any) -> str:
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()[:20]


def episode_keys(cfg, seed: int, model: str, rescramble: bool, code: str,
                 extra: Mapping | None = None) -> tuple[str, str]:
    """(key, demo_key): hashes of everything that shapes the episode, and its demonstration;
    ``extra``: more that shapes both (e.g. the recorded stream an experiment learns from)."""
    d = cfg.to_dict()
    d["world"]["seed"] = seed
    for s in IDLE_SECTIONS:
        d.pop(s, None)
    more = {"extra": dict(extra)} if extra else {}
    key = _digest({"config": d, "seed": seed, "model": model, "rescramble": bool(rescramble), "code": code, **more})
    demo = {s: d[s] for s in DEMO_SECTIONS}
    return key, _digest({"demo": demo, "seed": seed, "code": code, **more})


def build_plan(axes: list[tuple[str, Any]], seeds: Any, combine: str = "grid", config: str | None = None,
               base: Mapping | None = None, settings: Mapping | None = None, stage: str | None = None,
               code: str | None = None, extra: Mapping | None = None) -> Plan:
    """Validate everything and expand the axes and seeds into episodes (ConfigError naming the
    first bad field or value). ``settings``: base values of cups, source, retrieval_model,
    rescramble."""
    from ..config import load_config
    from .version import code_version

    if combine not in COMBINE:
        raise ConfigError(f"combine = {combine!r} is not allowed: one of 'grid', 'zip'")
    seed_list = parse_seeds(seeds)
    cfg = load_config(config)
    model, rescramble = cfg.retrieval.model, False
    if stage is not None:
        cfg, model = _with_stage(cfg, model, stage, "stage")
    if base:
        try:
            cfg = update(cfg, base)
        except ConfigError as exc:
            raise ConfigError(f"base: {exc}") from None
        if "retrieval" in base and "model" in base["retrieval"]:
            model = cfg.retrieval.model
    for name, value in (settings or {}).items():
        if value is None:
            continue
        c = _canonical(name)
        if c == "retrieval_model":
            model = _check_setting(c, value, name)
        elif c == "rescramble":
            rescramble = _check_setting(c, value, name)
        else:
            cfg = _apply(cfg, c, value, name)
    try:
        validate(cfg)
    except ConfigError as exc:
        raise ConfigError(f"base configuration: {exc}") from None

    seen: dict[str, str] = {}
    checked: list[tuple[str, list]] = []
    for name, values in axes:
        c = _canonical(name)
        where = f"axis {name}"
        if not isinstance(values, (list, tuple)):
            values = [values]
        values = list(values)
        if not values:
            raise ConfigError(f"{where} is empty: give it at least one value")
        if c in seen:
            raise ConfigError(f"{where} is given twice (also as {seen[c]})")
        seen[c] = name
        norm = []
        for v in values:
            if c == "stage":
                _with_stage(cfg, model, v, where)  # the stage exists and its values are allowed
                norm.append(v)
            elif c in SETTINGS:
                norm.append(_check_setting(c, v, where))
            else:  # the field's own check: type and range (the whole configuration is checked below)
                got = _apply(cfg, c, v, where)
                sec, _, leaf = c.rpartition(".")
                obj = got
                for part in sec.split("."):
                    obj = getattr(obj, part)
                norm.append(getattr(obj, leaf))
        if len(set(map(repr, norm))) != len(norm):
            raise ConfigError(f"{where} repeats a value: {values}")
        checked.append((c if c in SETTINGS or c == "stage" else name, norm))  # named as the user named it

    if combine == "zip" and checked:
        lengths = {len(v) for _, v in checked}
        if len(lengths) > 1:
            raise ConfigError("combine = 'zip' needs axes of one length: "
                              + ", ".join(f"{a} has {len(v)}" for a, v in checked))
        points = [tuple((a, v[i]) for a, v in checked) for i in range(len(checked[0][1]))]
    else:
        points = [tuple(zip([a for a, _ in checked], combo)) for combo in
                  itertools.product(*[v for _, v in checked])]

    code = code or code_version()
    plan = Plan(checked, combine, seed_list, cfg, model, rescramble, points, code=code)
    for point in points:
        pcfg, pmodel, presc = cfg, model, rescramble
        for a, v in sorted(point, key=lambda av: av[0] != "stage"):  # a stage first, then the axes over it
            if a == "stage":
                pcfg, pmodel = _with_stage(pcfg, pmodel, v, "axis stage")
            elif a == "retrieval_model":
                pmodel = v
            elif a == "rescramble":
                presc = v
            else:
                pcfg = set_dotted(pcfg, _canonical(a), v)
        try:
            validate(pcfg)  # cross-field rules of the point's whole configuration
        except ConfigError as exc:
            where = ", ".join(f"{a} = {v!r}" for a, v in point)
            raise ConfigError(f"parameter point {where}: {exc}") from None
        for seed in seed_list:
            ecfg = dataclasses.replace(pcfg, world=dataclasses.replace(pcfg.world, seed=seed))
            key, demo_key = episode_keys(ecfg, seed, pmodel, presc, code, extra)
            plan.episodes.append(Episode(point, seed, pmodel, presc, ecfg, key, demo_key))
    return plan


def _task_data(e: Episode) -> dict:
    """What a task gets of an episode: plain data and the configuration (no simulator state)."""
    return {"key": e.key, "point": [list(p) for p in e.point], "seed": e.seed, "model": e.model,
            "rescramble": e.rescramble, "config": e.config}


def groups(episodes: list[Episode]) -> list[list[Episode]]:
    """Episodes that share a demonstration, in the order of their first episode; within a group,
    those that learn alike side by side (each change of learning settings learns again)."""
    from .tasks import learning_key

    out: dict[str, list[Episode]] = {}
    for e in episodes:
        out.setdefault(e.demo_key, []).append(e)
    result = []
    for g in out.values():
        keys = [learning_key(e.config) for e in g]
        first = {k: i for i, k in reversed(list(enumerate(keys)))}
        result.append([e for _, e in sorted(zip(keys, g), key=lambda ke: first[ke[0]])])
    return result


# a rough cost of one episode [s of CPU] by cups: the demonstration (once per group) and the
# child's imitation, measured on this project's 2-core machine (ground truth, under load:
# 2 cups 3.9 + 3.6-4.2 s, 3 cups 4.2 + 9.2 s; camera 5 cups 10.4 s whole, benchmarks/README.md)
DEMO_S = {2: 3.9, 3: 4.2, 4: 4.8, 5: 5.4, 6: 6.0, 7: 6.6, 8: 7.2}
IMITATION_S = {2: 4.0, 3: 7.0, 4: 9.0, 5: 11.0, 6: 13.0, 7: 15.0, 8: 17.0}


def estimate_cpu(episodes: list[Episode]) -> float:
    """CPU seconds the episodes would take (the demonstration once per group)."""
    total = 0.0
    for g in groups(episodes):
        n = g[0].config.world.n_cups
        total += DEMO_S.get(n, 6.0) + IMITATION_S.get(n, 12.0) * len(g)
    return total
