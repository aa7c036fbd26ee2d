// A searchable palette of the 33 grasps, grouped power / intermediate / precision as in the
// Feix taxonomy. Type a number or part of a name; Enter picks the only (or exact) match. The
// grasps are one Tab stop: the arrow keys move between them (a roving tabindex), Home and End
// go to the first and last, Enter or Space adds the focused one.

import { thumbnailUrl } from "./catalog.js";
import { el } from "./ui.js";

const CATEGORIES = [["power", "Power"], ["intermediate", "Intermediate"], ["precision", "Precision"]];
const NOT_EXPECTED = "not expected with this object";
const WHY_RULED_OUT = "the expert ruled it out; still recorded, as novel";

const HELP = "Or pick one below (arrow keys move, Enter adds); it shows on the hand.";

export class GraspPalette {
  constructor(container, grasps, { onPick }) {
    this.container = container;
    this.grasps = grasps;
    this.onPick = onPick;
    this.search = el("input", {
      type: "search", id: "grasp-search", autocomplete: "off",
      placeholder: "number or name, Enter adds it", "aria-describedby": "grasp-search-help",
    });
    this.search.addEventListener("input", () => {
      this.help.textContent = HELP;
      this.help.classList.remove("problem");
      this.filter();
    });
    this.search.addEventListener("keydown", (event) => this.searchKey(event));
    this.help = el("span", { id: "grasp-search-help", class: "hint", "aria-live": "polite" }, HELP);
    this.buttons = new Map();
    this.empty = el("p", { class: "palette-empty", hidden: true }, "No grasp matches.");
    const groups = CATEGORIES.map(([category, title]) => {
      const buttons = grasps.filter((g) => g.category === category).map((grasp) => {
        const button = el("button", {
          type: "button", class: "grasp", tabindex: "-1", dataset: { grasp: grasp.id },
          title: `${grasp.id} ${grasp.name} (${grasp.opposition} opposition)`,
          onclick: () => this.onPick(grasp),
          onfocus: () => this.rove(button),
        },
        el("img", { src: thumbnailUrl(grasp.id), alt: "", loading: "lazy", width: 48, height: 48 }),
        el("span", { class: "label" }, el("span", { class: "number" }, String(grasp.id)),
          el("span", { class: "name" }, grasp.name)),
        el("span", { class: "ruled-out", hidden: true },
          el("span", { "aria-hidden": "true" }, "⊘"),
          el("span", { class: "visually-hidden" }, `, ${NOT_EXPECTED}`)));
        this.buttons.set(grasp.id, button);
        return button;
      });
      return el("fieldset", { class: "palette-group", dataset: { category } },
        el("legend", {}, `${title} (${buttons.length})`), el("div", { class: "grasp-grid" }, buttons));
    });
    container.replaceChildren(
      el("div", { class: "palette-search" },
        el("label", { for: "grasp-search" }, "Find a grasp"), this.search,
        el("p", { class: "palette-notes" },
          this.help,
          el("span", { class: "palette-legend", title: WHY_RULED_OUT },
            el("span", { class: "swatch", "aria-hidden": "true" }, "⊘"),
            ` ${NOT_EXPECTED} `,
            el("span", { class: "why" }, `(${WHY_RULED_OUT})`)))),
      ...groups, this.empty);
    container.addEventListener("keydown", (event) => this.arrowKey(event));
    this.current = null;
    this.rove(this.shownButtons()[0]);
  }

  /** Mark the grasps the expert ruled out for the object (still allowed: novel evidence). */
  markInfeasible(ids) {
    for (const [id, button] of this.buttons) {
      const out = ids.includes(id);
      button.classList.toggle("infeasible", out);
      button.querySelector(".ruled-out").hidden = !out;
      button.title = button.title.replace(` — ${NOT_EXPECTED}`, "") + (out ? ` — ${NOT_EXPECTED}` : "");
    }
  }

  visible() {
    return this.grasps.filter((g) => !this.buttons.get(g.id).hidden);
  }

  match() {
    const text = this.search.value.trim().toLowerCase();
    if (!text) return null;
    const exact = this.grasps.find((g) => String(g.id) === text || g.name.toLowerCase() === text);
    const shown = this.visible();
    return exact || (shown.length === 1 ? shown[0] : null);
  }

  filter() {
    const text = this.search.value.trim().toLowerCase();
    for (const grasp of this.grasps) {
      const hit = !text || String(grasp.id) === text || grasp.name.toLowerCase().includes(text)
        || (/^\d+$/.test(text) && String(grasp.id).startsWith(text));
      this.buttons.get(grasp.id).hidden = !hit;
    }
    for (const group of this.container.querySelectorAll(".palette-group")) {
      group.hidden = ![...group.querySelectorAll(".grasp")].some((b) => !b.hidden);
    }
    const shown = this.shownButtons();
    this.empty.hidden = shown.length > 0;
    if (!shown.includes(this.current)) this.rove(shown[0] ?? null);
  }

  searchKey(event) {
    if (event.key === "ArrowDown" && this.current) {
      event.preventDefault();
      this.current.focus();
      return;
    }
    if (event.key !== "Enter" || event.ctrlKey || event.metaKey) return; // Ctrl+Enter: the page's
    event.preventDefault();
    const match = this.match();
    if (match) {
      this.onPick(match);
      this.search.value = ""; // ready for the next number
      this.filter();
      return;
    }
    // Enter found no single grasp: say so beside the search instead of doing nothing.
    const count = this.visible().length;
    const typed = this.search.value.trim();
    if (!typed) return;
    this.help.textContent = count
      ? `“${typed}” matches ${count} grasps: type more of the name or its number, or press ↓ to `
        + "pick one."
      : `No grasp matches “${typed}”.`;
    this.help.classList.add("problem");
  }

  /** The buttons not filtered out, in page order (the map follows the groups). */
  shownButtons() {
    return [...this.buttons.values()].filter((b) => !b.hidden);
  }

  /** Make `button` the palette's one Tab stop. */
  rove(button) {
    if (this.current && this.current !== button) this.current.tabIndex = -1;
    this.current = button;
    if (button) button.tabIndex = 0;
  }

  arrowKey(event) {
    const from = event.target.closest?.(".grasp");
    if (!from || event.altKey || event.ctrlKey || event.metaKey) return;
    const shown = this.shownButtons();
    const at = shown.indexOf(from);
    const next = {
      ArrowRight: () => shown[Math.min(at + 1, shown.length - 1)],
      ArrowLeft: () => shown[Math.max(at - 1, 0)],
      ArrowDown: () => nearestInRow(shown, from, 1),
      ArrowUp: () => nearestInRow(shown, from, -1),
      Home: () => shown[0],
      End: () => shown[shown.length - 1],
    }[event.key];
    if (!next) return;
    event.preventDefault();
    const target = next() ?? from;
    this.rove(target);
    target.focus();
  }
}

/** The button in the next row down (direction 1) or up (-1) whose centre is nearest `from`'s. */
function nearestInRow(buttons, from, direction) {
  const box = (b) => b.getBoundingClientRect();
  const origin = box(from);
  const centre = (r) => r.left + r.width / 2;
  const rows = buttons.map((b) => [b, box(b)])
    .filter(([, r]) => direction * (r.top - origin.top) > origin.height / 2);
  if (!rows.length) return null;
  const rowTop = direction > 0 ? Math.min(...rows.map(([, r]) => r.top))
    : Math.max(...rows.map(([, r]) => r.top));
  const row = rows.filter(([, r]) => Math.abs(r.top - rowTop) < origin.height / 2);
  return row.reduce((best, item) => (Math.abs(centre(item[1]) - centre(origin))
    < Math.abs(centre(best[1]) - centre(origin)) ? item : best))[0];
}
