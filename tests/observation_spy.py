"""Test helpers: an observation that records which entries a policy reads, and a TimeStep around it."""

from collections.abc import Mapping


class Recording(Mapping):
    """An observation that remembers which entries were read."""

    def __init__(self, obs):
        self._obs, self.read = obs, set()

    def __getitem__(self, key):
        self.read.add(key)
        return self._obs[key]

    def __iter__(self):
        return iter(self._obs)

    def __len__(self):
        return len(self._obs)


class Step:
    """A TimeStep whose observation is replaced (e.g. by a :class:`Recording`)."""

    def __init__(self, ts, obs):
        self._ts, self.observation = ts, obs

    def first(self):
        return self._ts.first()
