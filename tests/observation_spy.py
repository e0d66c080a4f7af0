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


def Step(ts, obs):
    """``ts`` with its observation replaced (e.g. by a :class:`Recording`)."""
    return ts._replace(observation=obs)  # a NamedTuple's public copy-with-changes
