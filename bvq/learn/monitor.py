"""Convergence monitors: the reward plateau and Q-table stability over a sliding window.

* **Plateau** (paper 3.2: "average episodic reward over a 200-episode sliding window ...
  terminated when improvements plateaued"). After each episode ``e >= 2W`` we compare the
  mean reward of the last ``W`` episodes with the ``W`` before them. The first episode where the
  newer window is *not* higher by more than two standard errors of the difference
  (``2 * sqrt(var_new/W + var_old/W)``, roughly a one-sided 98% test) is the plateau. The
  paper gives no threshold; this one adapts to the reward noise instead of being a magic number.
* **Stability** (paper Table 1, "Q-table stability"): the share of visited states whose greedy
  action has not changed at all during the last ``W`` episodes. States never visited are left
  out of the share (an all-zero row is trivially "stable"). Before episode ``W`` it is 0%.
"""

from __future__ import annotations

import math

from bvq.pipeline.reference import argmax


class Plateau:
    def __init__(self, window: int = 200):
        if window < 2:
            raise ValueError("plateau window must be at least 2 episodes")
        self.window = window
        self.rewards: list[float] = []
        self.episode: int | None = None  #: first plateau episode (0-based), None until found

    def add(self, reward: float) -> bool:
        """Record one episode's reward; True the first time the plateau is detected."""
        self.rewards.append(reward)
        w = self.window
        n = len(self.rewards)
        if self.episode is not None or n < 2 * w:
            return False
        new = self.rewards[n - w:]
        old = self.rewards[n - 2 * w:n - w]
        mn, mo = sum(new) / w, sum(old) / w
        vn = sum((x - mn) ** 2 for x in new) / (w - 1)
        vo = sum((x - mo) ** 2 for x in old) / (w - 1)
        if mn - mo <= 2.0 * math.sqrt(vn / w + vo / w):
            self.episode = n - 1
            return True
        return False

    def window_mean(self) -> float:
        tail = self.rewards[-self.window:]
        return sum(tail) / len(tail) if tail else 0.0


class Stability:
    def __init__(self, n_states: int, window: int = 200):
        self.window = window
        self.greedy = [0] * n_states  # the all-zero table's greedy action (ties -> lowest index)
        self.last_change = [0] * n_states
        self.visited = [False] * n_states

    def update(self, episode: int, q: list[list[float]], visited: list[bool]) -> float:
        """After ``episode``: note greedy changes, return the stable share in percent."""
        greedy, last, seen = self.greedy, self.last_change, self.visited
        for s, row in enumerate(q):
            if visited[s]:
                seen[s] = True
            best = argmax(row)
            if best != greedy[s]:
                greedy[s] = best
                last[s] = episode
        n_seen = sum(seen)
        if n_seen == 0 or episode + 1 < self.window:
            return 0.0
        cut = episode + 1 - self.window
        stable = sum(1 for s in range(len(q)) if seen[s] and last[s] < cut)
        return 100.0 * stable / n_seen
