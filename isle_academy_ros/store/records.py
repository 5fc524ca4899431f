"""What leaves the store: frozen dataclasses (never ORM rows), times naive UTC."""
from __future__ import annotations

from dataclasses import dataclass, field
from datetime import datetime

__all__ = ['UserRecord', 'GroupRecord', 'SessionRecord', 'PenaltyRecord', 'SessionDetail',
           'Curve', 'GroupCell', 'GroupTable', 'LoginResult']


@dataclass(frozen=True)
class UserRecord:
    id: int
    username: str
    display_name: str
    role: str
    can_log_in: bool = False


@dataclass(frozen=True)
class GroupRecord:
    id: int
    name: str


@dataclass(frozen=True)
class SessionRecord:
    """One stored session (``total`` in points out of 100)."""
    id: int
    trainee: str
    name: str
    scenario: str
    title: str
    started_at: datetime
    ended_at: datetime
    state: str
    total: float
    software_version: str
    bag_path: str
    checksum: str
    repaired: bool
    live_total: float = 0.0
    live_breakdown_equal: bool = True


@dataclass(frozen=True)
class PenaltyRecord:
    elapsed_s: float
    penalty: str
    instrument: str
    body: str
    points: float


@dataclass(frozen=True)
class SessionDetail:
    session: SessionRecord
    breakdown: dict
    penalties: tuple[PenaltyRecord, ...] = ()


@dataclass(frozen=True)
class Curve:
    """A trainee's learning curve in one scenario: ``runs`` = (run number, total) in
    order, ``cohort`` = (run number, mean total of every trainee's run of that number)."""
    scenario: str
    runs: tuple[tuple[int, float], ...]
    cohort: tuple[tuple[int, float], ...]


@dataclass(frozen=True)
class GroupCell:
    best: float
    latest: float
    runs: int


@dataclass(frozen=True)
class GroupTable:
    """The trainee × scenario table of a group (best and latest totals)."""
    group: GroupRecord
    trainees: tuple[UserRecord, ...]
    scenarios: tuple[str, ...]
    cells: dict[tuple[str, str], GroupCell] = field(default_factory=dict)

    def cell(self, trainee: str, scenario: str) -> GroupCell | None:
        return self.cells.get((trainee, scenario))


@dataclass(frozen=True)
class LoginResult:
    """``status``: ``ok`` (``user`` set), ``refused`` (unknown user or wrong password, not
    told apart) or ``locked`` (too many failures: ``retry_after_s``)."""
    status: str
    user: UserRecord | None = None
    retry_after_s: int = 0
