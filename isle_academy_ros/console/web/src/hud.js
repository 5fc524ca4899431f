// The HUD: instruction, what to avoid and state (/scenario/status), live score (/score/*), the final
// breakdown, warnings (workspace limit, trackers from /diagnostics, arms holding).
const $ = (id) => document.getElementById(id);

// The one line that says what to avoid ('' when there is nothing to say): the HUD shows
// it under the instruction, the menu as each exercise's tooltip.
export function avoidText(avoid) {
  const lines = Array.isArray(avoid) ? avoid.filter((l) => typeof l === 'string' && l) : [];
  return lines.length ? `Avoid: ${lines.join(' · ')}` : '';
}

export class Hud {
  constructor() {
    this.warnings = new Map();
    this.score = null;
  }

  // The page's two connections: the one it receives on, and its outbox's (its input).
  connection(state, input) {
    $('connection').textContent = `bridge: ${state}` + (input === state ? '' : ` (input: ${input})`);
  }

  status(status) {
    $('scenario-label').textContent = `${status.title || status.scenario} — ${status.label || status.state}`;
    $('instruction').textContent = status.instruction || '';
    $('avoid').textContent = avoidText(status.avoid);
    if (status.state === 'running') $('final').hidden = true;
  }

  total(vector) {
    this.score = vector.x;
    $('score-total').textContent = vector.x.toFixed(1);
    $('score-parts').textContent = ` (efficiency ${vector.y.toFixed(1)}, penalties −${vector.z.toFixed(1)})`;
  }

  final(text) {
    const final = JSON.parse(text);
    const lines = [`Final — ${final.title}: ${final.state}, total ${final.total.toFixed(2)}`];
    for (const m of final.metrics) lines.push(`  ${m.name}: ${m.value.toFixed(3)} ${m.unit}  ${m.points.toFixed(1)}/${m.max_points}`);
    for (const p of final.penalties) lines.push(`  penalty ${p.name}: ${p.count} → −${p.points.toFixed(1)}`);
    $('final').textContent = lines.join('\n');
    $('final').hidden = false;
  }

  warn(key, text) {
    if (text) this.warnings.set(key, text); else this.warnings.delete(key);
    $('warnings').textContent = [...this.warnings.values()].join(' · ');
  }

  diagnostics(array) {
    for (const status of array.status || []) {
      this.warn(`diag:${status.name}`, status.level > 0 ? `${status.name}: ${status.message}` : '');
    }
  }
}
