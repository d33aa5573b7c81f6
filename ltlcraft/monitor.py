"""Online LTL monitoring: feed a robot's provided services one at a time, get a verdict per step.

`Monitor(goal)` runs the goal's Büchi automaton (from `logic.translate`, exclusive letters: one
service per step) as a lazily determinised subset construction. A deterministic state is the set
of (automaton state, acceptance sets visited since that run's last lap) over all runs that are
still alive, where a run is alive while its state has a non-empty language (`nonempty_states`):
so the state set is empty exactly when no continuation of the word read so far can satisfy the
goal, the bad-prefix semantics of the offline verifier. A run completes a *lap* when it has
visited every acceptance set; it then starts collecting again from none.

Each deterministic state is built once, on first reach, with its `MonitorVerdict`; its successors are
cached per service in a dict, so after warm-up a step is two dict look-ups and returns a shared
`MonitorVerdict` (no allocation): constant work per step for a given automaton. The table lives in a
`MonitorTable` shared by every monitor of the same goal and alphabet.
"""
from __future__ import annotations

import functools
from collections.abc import Iterable
from dataclasses import dataclass

from ltlcraft.logic.buchi import Buchi, letter_mask, nonempty_states
from ltlcraft.logic.formula import Formula
from ltlcraft.logic.parse import parse
from ltlcraft.logic.translate import translate
from ltlcraft.vocab import Verdict

# The letter standing for "a service the goal does not name" in an open alphabet; no service
# name can equal it (it holds a NUL, which the LTL lexer never produces in an atom).
OTHER = "\0other"

# A deterministic state: (automaton state, acceptance marks since that run's last lap) pairs.
_Key = tuple[frozenset[tuple[int, int]], bool]


@dataclass(frozen=True, slots=True)
class MonitorVerdict:
    """The monitor's verdict after a step.

    `status` is `Verdict.VIOLATED` (no continuation satisfies the goal; final) or
    `Verdict.INCONCLUSIVE` (an online monitor never certifies: that needs the lasso).
    `progress`: the acceptance sets (indices into 0..n_acc-1) some live run has visited since its
    last lap; `lap`: this step completed a lap of some run (it visited every set). A goal whose
    automaton has no acceptance set (every infinite run accepts) never reports progress.
    """

    status: Verdict
    progress: frozenset[int]
    lap: bool

    @property
    def violated(self) -> bool:
        """No continuation of the word read so far satisfies the goal."""
        return self.status is Verdict.VIOLATED


class MonitorTable:
    """The lazily built deterministic automaton of one goal over one alphabet (shared by monitors).

    States are numbered from 0 (the initial one); `successor(state, service)` builds what is
    missing and caches it, `rows[state]` is the cache a monitor reads directly.
    """

    def __init__(self, aut: Buchi, letters: dict[str, int]) -> None:
        self.aut = aut
        self._letters = letters  # service -> letter bitmask over aut.atoms (unknown: see `letter`)
        self._live = nonempty_states(aut)
        self._full = aut.all_marks
        self._ids: dict[_Key, int] = {}
        self.keys: list[_Key] = []
        self.verdicts: list[MonitorVerdict] = []
        self.dead: list[bool] = []  # per state: violated (read in the hot path as a plain list)
        self.rows: list[dict[str, int]] = []
        start = frozenset({(aut.initial, 0)}) if aut.initial in self._live else frozenset()
        self._state((start, False))

    def letter(self, service: str) -> int:
        """The letter bitmask of `service`; one the alphabet does not know matches no edge."""
        return self._letters.get(service, self._letters.get(OTHER, 0))

    def _state(self, key: _Key) -> int:
        sid = self._ids.get(key)
        if sid is None:
            sid = self._ids[key] = len(self.keys)
            self.keys.append(key)
            runs, lap = key
            progress = frozenset(i for i in range(self.aut.n_acc) if any(m >> i & 1 for _, m in runs))
            self.dead.append(not runs)
            self.verdicts.append(MonitorVerdict(Verdict.INCONCLUSIVE if runs else Verdict.VIOLATED,
                                         frozenset(range(self.aut.n_acc)) if lap else progress, lap))
            self.rows.append({})
        return sid

    def successor(self, state: int, service: str) -> int:
        """The state after reading `service` in `state` (built and cached on first use)."""
        row = self.rows[state]
        nxt = row.get(service)
        if nxt is None:
            nxt = row[service] = self._state(self._step(self.keys[state][0], self.letter(service)))
        return nxt

    def _step(self, runs: frozenset[tuple[int, int]], letter: int) -> _Key:
        """The successor runs on `letter`: live destinations only, each run's marks accumulated and
        reset after a lap; a run dominated by one in the same automaton state with more marks is
        dropped (it has the same futures and less progress)."""
        best: dict[int, set[int]] = {}
        lap = False
        full = self._full
        for q, marks in runs:
            for e in self.aut.edges[q]:
                if e.dst in self._live and e.matches(letter):
                    m = marks | e.marks
                    if full and m == full:
                        lap, m = True, 0
                    best.setdefault(e.dst, set()).add(m)
        out = frozenset((q, m) for q, ms in best.items() for m in ms
                        if not any(o != m and o & m == m for o in ms))
        return out, lap


@functools.lru_cache(maxsize=256)
def monitor_table(goal: Formula, services: frozenset[str] | None) -> MonitorTable:
    """The shared table of `goal` over `services` (None: an open alphabet, see `Monitor`)."""
    atoms = sorted(goal.atoms() | services) if services is not None else [*sorted(goal.atoms()), OTHER]
    aut = translate(goal, exclusive=True, atoms=atoms)
    letters = {name: letter_mask(aut, (name,)) for name in atoms}
    return MonitorTable(aut, letters)


class Monitor:
    """Monitors one agent's goal online: `step(service)` after each service it provides.

    `services` is the agent's alphabet (its services; the goal's atoms are added): a service
    outside it is a letter no run can read, so it violates, as in the offline verifier. With
    `services` None the alphabet is open: any service the goal does not name is "something else".
    """

    __slots__ = ("_dead", "_rows", "_state", "_verdicts", "goal", "steps", "table", "violated_at")

    def __init__(self, goal: str | Formula, services: Iterable[str] | None = None) -> None:
        self.goal = parse(goal) if isinstance(goal, str) else goal
        self.table = monitor_table(self.goal, None if services is None else frozenset(services))
        self._rows = self.table.rows
        self._verdicts = self.table.verdicts
        self._dead = self.table.dead
        self._state = 0
        self.steps = 0  # services read so far
        # The length of the bad prefix (0: the goal is unsatisfiable), None while not violated.
        self.violated_at: int | None = 0 if self._verdicts[0].violated else None

    @property
    def state(self) -> int:
        """The id of the current deterministic state in `table` (equal ids: equal futures)."""
        return self._state

    @property
    def verdict(self) -> MonitorVerdict:
        """The verdict on the services read so far."""
        return self._verdicts[self._state]

    def step(self, service: str) -> MonitorVerdict:
        """Read one provided service and return the verdict on the word so far."""
        nxt = self._rows[self._state].get(service)
        if nxt is None:
            nxt = self.table.successor(self._state, service)
        self._state = nxt
        self.steps += 1
        if self._dead[nxt] and self.violated_at is None:
            self.violated_at = self.steps
        return self._verdicts[nxt]

    def run(self, services: Iterable[str]) -> MonitorVerdict:
        """`step` through every service; the last verdict (the current one if there are none)."""
        for service in services:
            self.step(service)
        return self.verdict
