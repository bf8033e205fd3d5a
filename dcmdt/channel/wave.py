"""The channel's peristaltic wave as data (Alexiadis, section 2.3, Tables 1 and 3).

Time is divided into sub-periods t_w. In sub-period j each pocket k receives a force state
+1 (up: contraction), -1 (down) or 0 (none). Each pocket k >= 1 runs the haustrum dynamics
[-1, 0, +1 x hold] starting at sub-period 2k - 1, so the pattern shifts by one pocket every two
sub-periods; pocket 0 (closed by the wall) starts directly with its hold at sub-period 1. The
experiments' wave ("old", Table 1) holds a contraction for 2 sub-periods, the paper's second
wave ("new", Table 3) for 5. A peristaltic period is T_w = (2N + 5) t_w (eq. above 1) and the
wave speed V_w = (N + 1) b / T_w (eq. 1).

Note on Table 1: its last row, labelled (2N + 5) t_w, shows pocket N up. By the rule the table
itself states (every two rows the pattern shifts by one pocket) pocket N is up in sub-periods
2N + 1 and 2N + 2; only the 5-sub-period hold of Table 3 keeps it up until 2N + 5. The tables'
explicit rows (Table 1: sub-periods 0-6, Table 3: 0-9) are reproduced cell by cell
(tests/test_channel_unit.py); the generated table is the rule's, with rows 2N + 3 ... 2N + 4 at
rest for the old wave.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

HOLD_SUBPERIODS = {"old": 2, "new": 5}


def subperiods_per_wave(n_last: int) -> int:
    """2N + 5 sub-periods per peristaltic period (N = index of the last pocket)."""
    return 2 * n_last + 5


def wave_table(n_last: int, wave: str = "old") -> np.ndarray:
    """Force states, shape (2N + 5, N + 1): row = sub-period 0 ... 2N + 4, column = pocket."""
    if wave not in HOLD_SUBPERIODS:
        raise ValueError(f"wave has value {wave!r}; allowed: {sorted(HOLD_SUBPERIODS)}")
    if n_last < 1:
        raise ValueError(f"N has value {n_last!r}; allowed: an integer >= 1")
    hold = HOLD_SUBPERIODS[wave]
    rows = subperiods_per_wave(n_last)
    table = np.zeros((rows, n_last + 1), dtype=int)
    table[1:1 + hold, 0] = 1
    for k in range(1, n_last + 1):
        down = 2 * k - 1
        table[down, k] = -1
        table[down + 2:min(down + 2 + hold, rows), k] = 1
    return table


@dataclass(frozen=True)
class ChannelWave:
    """One peristaltic wave of the channel: N, the sub-period t_w and the pocket length b."""
    n_last: int = 9
    subperiod_s: float = 1.0
    pocket_length_m: float = 0.02
    wave: str = "old"

    @property
    def period_s(self) -> float:
        """T_w = (2N + 5) t_w."""
        return subperiods_per_wave(self.n_last) * self.subperiod_s

    @property
    def speed_m_s(self) -> float:
        """V_w = (N + 1) b / T_w (eq. 1)."""
        return (self.n_last + 1) * self.pocket_length_m / self.period_s

    @classmethod
    def for_speed(cls, speed_m_s: float, n_last: int = 9, pocket_length_m: float = 0.02,
                  wave: str = "old") -> "ChannelWave":
        """The wave of speed V_w: t_w = (N + 1) b / ((2N + 5) V_w)."""
        tw = (n_last + 1) * pocket_length_m / (subperiods_per_wave(n_last) * speed_m_s)
        return cls(n_last, tw, pocket_length_m, wave)

    def table(self) -> np.ndarray:
        return wave_table(self.n_last, self.wave)

    def state(self, t_s: float) -> np.ndarray:
        """Force state of every pocket at time t (waves repeat every T_w)."""
        row = int(np.floor(t_s / self.subperiod_s)) % subperiods_per_wave(self.n_last)
        return self.table()[row]
