"""The final breakdown of a session as a person reads it (bringup, score)."""
from __future__ import annotations

__all__ = ['format_breakdown']


def format_breakdown(final: dict) -> str:
    """The final breakdown as a small text table."""
    lines = [f"Final score — {final['title']} ({final['state']}, "
             f"{final['repetitions_completed']}/{final['repetitions']} repetitions)"]
    for m in final['metrics']:
        lines.append(f"  {m['name']:<22} {m['value']:>10.3f} {m['unit']:<3} "
                     f"{m['points']:>7.2f} / {m['max_points']:.0f}")
    for p in final['penalties']:
        lines.append(f"  penalty {p['name']:<14} {p['count']:>10d} ×   "
                     f"{-p['points']:>7.2f}")
    lines.append(f"  {'efficiency':<22} {'':>14} {final['efficiency_points']:>7.2f}")
    lines.append(f"  {'penalties':<22} {'':>14} {-final['penalty_points']:>7.2f}")
    lines.append(f"  {'TOTAL':<22} {'':>14} {final['total']:>7.2f}")
    return '\n'.join(lines)
