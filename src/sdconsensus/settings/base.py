"""What every settings class shares: :func:`setting` for its fields and :class:`Settings`
for the checks on creation, the builders from the config and from parsed flags, and the
mapping form that Snakemake's ``params:`` compare (see :mod:`sdconsensus.settings`)."""

from __future__ import annotations

import dataclasses

from sdconsensus import domains

#: the root seed of every random draw, unless the config or --seed says otherwise
DEFAULT_SEED = 20140601


def setting(*key, default=dataclasses.MISSING, domain=None, flag=None, factory=None):
    """A settings field read from config key ``key`` (a path of names; none: a setting of
    the library and the CLI only).

    ``domain`` names the field's entry of :data:`domains.DOMAINS` (each value of a tuple
    is checked); ``flag`` the parsed command-line flag that sets it (default: the
    field's own name; ``""``: no flag); ``factory`` makes the default when it is not a
    constant.
    """
    meta = {"config": key or None, "domain": domain, "flag": flag}
    if factory is not None:
        return dataclasses.field(default_factory=factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


class Settings:
    """What every settings class shares: checks on creation, the config and flag builders,
    the mapping form for Snakemake."""

    def __post_init__(self):
        for f in dataclasses.fields(self):
            kind = f.metadata.get("domain")
            value = getattr(self, f.name)
            if kind is None or value is None:
                continue
            if isinstance(value, (tuple, list)):
                value = tuple(domains.check(kind, v, f.name) for v in value)
            else:
                value = domains.check(kind, value, f.name)
            object.__setattr__(self, f.name, value)
        self.check()

    def check(self):
        """Conditions between fields (a subclass's); raise :class:`domains.DomainError`."""

    @classmethod
    def from_config(cls, config, **overrides):
        """From a validated config (every key present): each field from its key, unless
        given in ``overrides`` (say the curves' own tolerance)."""
        values = {}
        for f in dataclasses.fields(cls):
            if f.name in overrides:
                values[f.name] = overrides.pop(f.name)
                continue
            node = config
            for k in f.metadata["config"] or ():
                node = node.get(k) if isinstance(node, dict) else None
            if f.metadata["config"] and node is not None:
                values[f.name] = tuple(node) if isinstance(node, list) else node
        if overrides:
            raise TypeError(f"{cls.__name__}: unknown settings {sorted(overrides)}")
        return cls(**values)

    @classmethod
    def from_args(cls, args):
        """From parsed flags: each field from its flag where the command has it and it was
        given a value; the default otherwise."""
        values = {}
        for f in dataclasses.fields(cls):
            flag = f.metadata.get("flag")
            value = None if flag == "" else getattr(args, flag or f.name, None)
            if value is not None:
                values[f.name] = tuple(value) if isinstance(value, list) else value
        return cls(**values)

    def as_params(self) -> dict:
        """The settings as a plain, sorted mapping (tuples as lists), for ``params:``."""
        out = {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}
        return {k: list(v) if isinstance(v, tuple) else v for k, v in sorted(out.items())}

    @classmethod
    def from_params(cls, params: dict):
        """The object back from :meth:`as_params`."""
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = set(params) - names
        if unknown:
            raise TypeError(f"{cls.__name__}: unknown settings {sorted(unknown)}")
        return cls(**{k: tuple(v) if isinstance(v, list) else v for k, v in params.items()})

    def replace(self, **changes):
        """A copy with ``changes`` (checked like a new object)."""
        return dataclasses.replace(self, **changes)
