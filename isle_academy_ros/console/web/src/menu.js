// The scenario menu: one button per entry of /scenario/list (its tooltip: what to avoid);
// choosing one sends `start <name>` on /scenario/command.
import { avoidText } from './hud.js';

export class Menu {
  constructor(element, onChoose) {
    this.element = element;
    this.onChoose = onChoose;
  }

  list(entries) {
    this.element.replaceChildren();
    for (const entry of entries) {
      const button = document.createElement('button');
      button.dataset.scenario = entry.name;
      button.textContent = entry.error ? `${entry.name} (broken)` : entry.title;
      button.disabled = Boolean(entry.error);
      const avoid = avoidText(entry.avoid);
      if (avoid) button.title = avoid;
      button.addEventListener('click', () => this.onChoose(entry.name));
      this.element.appendChild(button);
    }
  }
}
