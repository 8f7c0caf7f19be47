"""A Box space with the part of gymnasium.spaces.Box's interface that sapps's envs need, for when
gymnasium is not installed. With gymnasium, sapps uses gymnasium.spaces.Box itself."""
import numpy as np


class Box:
    def __init__(self, low, high, shape=None, dtype=np.float64, seed=None):
        self.dtype = np.dtype(dtype)
        shape = tuple(shape) if shape is not None else np.shape(low)
        self.shape = shape
        self.low = np.broadcast_to(np.asarray(low, dtype=self.dtype), shape).copy()
        self.high = np.broadcast_to(np.asarray(high, dtype=self.dtype), shape).copy()
        self._rng = np.random.default_rng(seed)

    def seed(self, seed=None):
        self._rng = np.random.default_rng(seed)
        return [seed]

    def sample(self):
        """Uniform where both bounds are finite, normal where neither is, exponential on a half line."""
        low, high = self.low, self.high
        out = np.empty(self.shape, dtype=self.dtype)
        both = np.isfinite(low) & np.isfinite(high)
        out[both] = self._rng.uniform(low[both], high[both])
        none = ~np.isfinite(low) & ~np.isfinite(high)
        out[none] = self._rng.normal(size=int(none.sum()))
        lo = np.isfinite(low) & ~np.isfinite(high)
        out[lo] = low[lo] + self._rng.exponential(size=int(lo.sum()))
        hi = ~np.isfinite(low) & np.isfinite(high)
        out[hi] = high[hi] - self._rng.exponential(size=int(hi.sum()))
        return out

    def contains(self, x):
        x = np.asarray(x)
        return x.shape == self.shape and bool(np.all(x >= self.low) and np.all(x <= self.high))

    __contains__ = contains

    def __repr__(self):
        return f"Box({self.low.min()}, {self.high.max()}, {self.shape}, {self.dtype})"
