"""A stand-in with the few parts of gymnasium's API that sapps touches (Env, spaces.Box, register,
registry, make), so that the tests exercise sapps's gymnasium code path where gymnasium itself is not
installable (it is not a Debian package). Not gymnasium: only what the tests need."""
import importlib

import numpy as np

from . import spaces  # noqa: F401

registry = {}


class EnvSpec:
    def __init__(self, id, entry_point, kwargs):
        self.id, self.entry_point, self.kwargs = id, entry_point, dict(kwargs)


class Env:
    metadata = {"render_modes": []}
    spec = None

    def reset(self, *, seed=None, options=None):
        if seed is not None:
            self.np_random = np.random.default_rng(seed)


def register(id, entry_point, kwargs=None):
    registry[id] = EnvSpec(id, entry_point, kwargs or {})


def make(id, **kwargs):
    spec = registry[id]
    module, name = spec.entry_point.split(":")
    env = getattr(importlib.import_module(module), name)(**dict(spec.kwargs, **kwargs))
    env.spec = spec
    return env
