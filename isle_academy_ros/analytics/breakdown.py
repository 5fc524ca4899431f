"""The final breakdown of a session as a person reads it (bringup, score)."""
from __future__ import annotations

from isle_academy_ros.interfaces.breakdown import FinalBreakdown

__all__ = ['format_breakdown']


def format_breakdown(final: FinalBreakdown) -> str:
    """The final breakdown as a small text table."""
    why = f': {final.reason}' if final.reason and final.state != 'passed' else ''
    lines = [f'Final score — {final.title} ({final.state}{why}, '
             f'{final.repetitions_completed}/{final.repetitions} repetitions)']
    for m in final.metrics:
        lines.append(f'  {m.name:<22} {m.value:>10.3f} {m.unit:<3} '
                     f'{m.points:>7.2f} / {m.max_points:.0f}')
    for p in final.penalties:
        lines.append(f'  penalty {p.name:<14} {p.count:>10d} ×   {-p.points:>7.2f}')
    lines.append(f"  {'efficiency':<22} {'':>14} {final.efficiency_points:>7.2f}")
    lines.append(f"  {'penalties':<22} {'':>14} {-final.penalty_points:>7.2f}")
    lines.append(f"  {'TOTAL':<22} {'':>14} {final.total:>7.2f}")
    return '\n'.join(lines)
