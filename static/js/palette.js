// A searchable palette of the 33 grasps, grouped power / intermediate / precision as in the
// Feix taxonomy. Type a number or part of a name; Enter picks the only (or exact) match.

import { thumbnailUrl } from "./catalog.js";
import { el } from "./ui.js";

const CATEGORIES = [["power", "Power"], ["intermediate", "Intermediate"], ["precision", "Precision"]];

export class GraspPalette {
  constructor(container, grasps, { onPick }) {
    this.container = container;
    this.grasps = grasps;
    this.onPick = onPick;
    this.search = el("input", {
      type: "search", id: "grasp-search", autocomplete: "off",
      placeholder: "number or name, Enter adds it", "aria-describedby": "grasp-search-help",
    });
    this.search.addEventListener("input", () => this.filter());
    this.search.addEventListener("keydown", (event) => {
      if (event.key !== "Enter" || event.ctrlKey || event.metaKey) return; // Ctrl+Enter: the page's
      event.preventDefault();
      const match = this.match();
      if (match) {
        this.onPick(match);
        this.search.value = ""; // ready for the next number
        this.filter();
      }
    });
    this.buttons = new Map();
    this.empty = el("p", { class: "palette-empty", hidden: true }, "No grasp matches.");
    const groups = CATEGORIES.map(([category, title]) => {
      const buttons = grasps.filter((g) => g.category === category).map((grasp) => {
        const button = el("button", {
          type: "button", class: "grasp", dataset: { grasp: grasp.id },
          title: `${grasp.id} ${grasp.name} (${grasp.opposition} opposition)`,
          onclick: () => this.onPick(grasp),
        },
        el("img", { src: thumbnailUrl(grasp.id), alt: "", loading: "lazy", width: 56, height: 56 }),
        el("span", { class: "number" }, String(grasp.id)),
        el("span", { class: "name" }, grasp.name));
        this.buttons.set(grasp.id, button);
        return button;
      });
      return el("fieldset", { class: "palette-group", dataset: { category } },
        el("legend", {}, `${title} (${buttons.length})`), el("div", { class: "grasp-grid" }, buttons));
    });
    container.replaceChildren(
      el("div", { class: "palette-search" },
        el("label", { for: "grasp-search" }, "Find a grasp"), this.search,
        el("span", { id: "grasp-search-help", class: "hint" },
          "Or click a grasp below: each one is added and shown on the hand. Ctrl+Enter records."),
        el("p", { class: "palette-legend" }, el("span", { class: "swatch" }),
          " not expected with this object (the expert ruled it out; still recorded, as novel)")),
      ...groups, this.empty);
  }

  /** Mark the grasps the expert ruled out for the object (still allowed: novel evidence). */
  markInfeasible(ids) {
    for (const [id, button] of this.buttons) {
      const out = ids.includes(id);
      button.classList.toggle("infeasible", out);
      button.title = button.title.replace(/ — not expected with this object$/, "")
        + (out ? " — not expected with this object" : "");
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
    this.empty.hidden = this.visible().length > 0;
  }
}
