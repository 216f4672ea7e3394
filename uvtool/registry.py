"""The one registry pattern behind every family of methods (parameterizations, morph and
deform methods, face metrics, file formats).

An `Entry` names its target by ``"module:attribute"`` and imports it only when it is used, so
that listing a family (for ``--help`` and the CLI's choices) imports nothing heavy. Each entry
declares the options its target accepts: `Registry.check_options` refuses any other, so an
option given to a method that does not take it is an error, never silently ignored.
"""

import importlib
from collections.abc import Mapping
from dataclasses import dataclass

from .errors import InputError


class UnknownName(InputError, KeyError):
    """A name that is not in a registry (an input error, and a KeyError for mapping code)."""


@dataclass(frozen=True)
class Entry:
    """One member of a family.

    Attributes
    ----------
    name : str
        The name users type (``--method NAME``).
    target : str
        ``"module:attribute"`` of the function or class, imported on first use.
    summary : str
        One line for ``--help`` and the docs.
    options : tuple of str
        Keyword options the target accepts (beyond its positional inputs).
    kind : str
        A sub-family, e.g. "fixed-boundary" (free text).
    """

    name: str
    target: str
    summary: str
    options: tuple = ()
    kind: str = ""

    def load(self):
        """The target object (function or class)."""
        mod, attr = self.target.split(":")
        return getattr(importlib.import_module(mod), attr)

    def __call__(self, *args, **kwargs):
        return self.load()(*args, **kwargs)


class Registry(Mapping):
    """An ordered, read-only mapping name -> `Entry`, with a default and option checks.

    Parameters
    ----------
    family : str
        What the entries are ("parameterization", "morph method", ...), for messages.
    entries : list of Entry
    default : str, optional
        The name used when the user gives none.
    """

    def __init__(self, family, entries, default=None):
        self.family = family
        self._entries = {e.name: e for e in entries}
        if len(self._entries) != len(entries):
            raise ValueError(f"duplicate names in the {family} registry")
        if default is not None and default not in self._entries:
            raise ValueError(f"default {default!r} is not in the {family} registry")
        self.default = default

    def __getitem__(self, name):
        try:
            return self._entries[name]
        except KeyError:
            raise UnknownName(f"unknown {self.family} {name!r}; use one of {', '.join(self._entries)}") from None

    def __contains__(self, name):
        return name in self._entries

    def __iter__(self):
        return iter(self._entries)

    def __len__(self):
        return len(self._entries)

    def check_options(self, name, options):
        """Raise InputError if `options` (names, or a dict) holds one that `name` does not take."""
        entry = self[name]
        extra = [o for o in options if o not in entry.options]
        if extra:
            takes = ", ".join(entry.options) if entry.options else "none"
            raise InputError(f"{self.family} {name!r} does not take {', '.join(sorted(extra))} "
                             f"(its options: {takes})")

    def help(self):
        """``name: summary`` of every entry, for a ``--help`` text."""
        return "; ".join(f"{e.name}: {e.summary}" for e in self._entries.values())
